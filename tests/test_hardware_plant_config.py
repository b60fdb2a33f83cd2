"""The virtual RedBot's physics plant is built from the config's ``physics`` section (issue 23), not model defaults.

Oracle: the config file itself; a change there (friction, pole length, supply, the servo table's voltage column)
must reach the plant's MuJoCo model, through `make_physics_plant` and through `cpg hw`'s option parsing.
"""

import argparse
from pathlib import Path

import numpy as np
import pytest
import yaml

from cpg.commands import hw
from cpg.errors import UserError
from cpg.hardware.virtual import make_physics_plant
from cpg.physics.evaluate import settings_from_config

ROOT = Path(__file__).resolve().parents[1]

def physics_section() -> dict:
    return yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["physics"]

def test_default_plant_is_the_config_model():
    plant = make_physics_plant()
    assert plant.sim.settings == settings_from_config(physics_section())

def test_a_config_change_reaches_the_plant(tmp_path):
    physics = physics_section()
    physics["model"] = {**physics["model"], "friction": 0.9, "pole_length_m": 0.7}
    physics["supply_v"] = 4.8
    plant = make_physics_plant(physics=physics, project=ROOT)
    assert plant.sim.settings.friction == 0.9 and plant.sim.settings.pole_length_m == 0.7
    assert plant.sim.model.geom_friction[plant.sim.foot_geoms[0]][0] == pytest.approx(0.9)
    base = make_physics_plant(physics=physics_section(), project=ROOT)
    assert np.all(plant.sim.stall < base.sim.stall)  # table01's 4.8 V stall torques are lower than its 6 V ones
    # the pole's inertia about its pivot scales with its length squared (uniform rod m L^2 / 3)
    assert not np.isclose(plant.sim.model.body_inertia.sum(), base.sim.model.body_inertia.sum())

def test_hw_options_read_the_physics_config(tmp_path):
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    config["physics"]["model"]["friction"] = 0.35
    for key in ("geometry", "servos"):
        config["physics"][key] = str(ROOT / config["physics"][key])
    (tmp_path / "config").mkdir()
    file = tmp_path / "config" / "config.yaml"
    file.write_text(yaml.safe_dump(config))
    parser = argparse.ArgumentParser()
    hw.add_arguments(parser)  # the real options (defaults of any others included)
    args = parser.parse_args(["virtual", "--plant", "physics", "--adc-noise", "0", "--sensor-seed", "3", "--config", str(file)])
    plant = hw._plant(args)
    assert plant.sim.settings.friction == 0.35 and plant.sensors.seed == 3

def test_missing_table_is_a_user_error(tmp_path):
    physics = physics_section()
    physics["geometry"] = "no/such/geometry.csv"
    with pytest.raises(UserError, match="physics.geometry"):
        make_physics_plant(physics=physics, project=tmp_path)
