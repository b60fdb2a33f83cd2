"""`cpg physics CONTROLLER`: a stored controller through the contact model, a short run.

Checks against what is known independently of the physics code: the commands in the
recording are the controller's own ticks (run here on the reference backend), a 2 s run has
too few strides for the verdict by construction (20 strides need > 13 s at 1.5 Hz), the GIF
has the config's size, and bad input is refused before any output.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from cpg.cli import main
from cpg.sim.backends import make_instance

DATA = Path(__file__).resolve().parent / "data" / "firmware"
HUMAN = DATA / "human_combined_controller.yaml"


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("physics") / "run"
    assert main(["physics", str(HUMAN), "--out", str(out), "--duration", "2", "--frequency", "1.5"]) == 0
    return out


def test_writes_verdict_video_and_recordings(short_run):
    from PIL import Image

    assert sorted(p.name for p in short_run.iterdir()) == ["physics.gif", "physics.mcap", "physics.rrd", "verdict.json"]
    verdict = json.loads((short_run / "verdict.json").read_text())
    assert verdict["pitch"] == "locked" and verdict["frequency_hz"] == 1.5 and verdict["frequency_source"] == "--frequency"
    assert verdict["gait"] == "human_combined" and verdict["controller"] == str(HUMAN)
    assert abs(verdict["simulated_s"] - 2.0) < 0.05
    assert verdict["verdict"]["walks"] is False and "enough_strides" in verdict["verdict"]["failed"]
    assert set(verdict["glued"]) == {"left_hip", "left_knee", "right_hip", "right_knee"}
    video = yaml.safe_load(Path("config/config.yaml").read_text())["physics"]["video"]
    with Image.open(short_run / "physics.gif") as gif:
        assert gif.size == (video["width"], video["height"]) and gif.n_frames >= 2


def test_recorded_commands_are_the_controllers_ticks(short_run):
    from cpg.model.controller import load_controller
    from cpg.record import read_mcap

    rec = read_mcap(short_run / "physics.mcap")
    assert rec.source == "physics" and rec.metadata["pitch"] == "locked"
    commands = rec.scalars["/physics/commands"]
    ctl = load_controller(HUMAN)
    ref = make_instance(ctl, "reference").run(len(commands.t)).commands_deg
    for k, joint in enumerate(ctl.joint_names):
        np.testing.assert_allclose(commands.values[joint], ref[:, k], atol=1e-6)
    assert len(commands.t) == 100  # 2 s of 20 ms ticks


def test_frequency_is_measured_from_a_known_sine():
    from cpg.commands.physics import measured_frequency_hz

    t = np.arange(500) * 0.02
    assert measured_frequency_hz(20 * np.sin(2 * np.pi * 1.3 * t + 0.4) + 5, 0.02) == pytest.approx(1.3, rel=1e-3)
    assert measured_frequency_hz(np.full(500, 3.0), 0.02) is None


def test_no_record_and_no_video(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["physics", str(HUMAN), "--out", str(out), "--duration", "2", "--pitch", "free", "--no-record",
                 "--no-video"]) == 0
    assert [p.name for p in out.iterdir()] == ["verdict.json"]
    verdict = json.loads((out / "verdict.json").read_text())
    assert verdict["pitch"] == "free" and verdict["frequency_source"] == "measured from the left hip's commands"
    assert verdict["frequency_hz"] == pytest.approx(1.5, rel=0.05)  # the human controller's gait (docs/human_controller.md)
    assert "measured from the left hip's commands" in capsys.readouterr().out


@pytest.mark.parametrize("argv, code, expect", [
    (["--pitch", "sideways"], 2, "argument --pitch: invalid choice"),
    (["--frequency", "0"], 2, "argument --frequency: must be a finite number > 0 Hz"),
    (["--duration", "7200"], 2, "--duration 7200 s is longer than 3600 s"),
    (["--config", "nothere.yaml"], 2, "--config: nothere.yaml is not a file"),
    (["--duration", "0.5", "--frequency", "1.5"], 2, "give at least 1.17 s"),  # settle 0.5 s + one 0.667 s period
])
def test_bad_options_are_refused_before_any_output(argv, code, expect, tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["physics", str(HUMAN), "--out", str(out), *argv]) == code
    err = capsys.readouterr().err
    assert expect in err and len(err.splitlines()) == 1, err
    assert not out.exists()


def test_a_controller_without_the_robots_joints_is_refused(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["physics", str(DATA / "half_centre_controller.yaml"), "--out", str(out), "--duration", "1"]) == 1
    err = capsys.readouterr().err
    assert "has no joint(s)" in err and len(err.splitlines()) == 1
    assert not out.exists()


def test_a_failing_recording_leaves_no_output(tmp_path, capsys, monkeypatch):
    import cpg.physics.recording
    from cpg.errors import UserError

    def full_disk(*args, **kwargs):
        (tmp_path / "o" / "physics.mcap").write_bytes(b"half")  # a half-written file
        raise UserError("physics.mcap: No space left on device")

    monkeypatch.setattr(cpg.physics.recording, "record_physics", full_disk)
    out = tmp_path / "o"
    out.mkdir()
    (out / "keep.txt").write_text("an older file")
    assert main(["physics", str(HUMAN), "--out", str(out), "--duration", "1.2", "--frequency", "1.5"]) == 1
    assert "No space left on device" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]  # no gif, no verdict, no half recording


def test_runs_from_another_directory(tmp_path, capsys, monkeypatch):
    """The config and its relative data paths are found from the checkout when the cwd has none."""
    monkeypatch.chdir(tmp_path)
    assert main(["physics", str(HUMAN), "--out", "o", "--duration", "1.2", "--frequency", "1.5", "--no-video",
                 "--no-record"]) == 0
    assert json.loads((tmp_path / "o" / "verdict.json").read_text())["simulated_s"] > 1.0


def test_a_controller_with_sensor_inputs_runs_closed_loop(tmp_path, capsys):
    """A controller that reads its foot switches hears them from the contact model (cpg.physics.closed_loop)."""
    from cpg.model.controller import load_controller
    from cpg.physics import Simulator
    from cpg.physics.closed_loop import run_closed_loop
    from cpg.physics.evaluate import settings_from_config
    from cpg.physics.sensors import SensorSettings
    from cpg.record import read_mcap
    from cpg.robot import load_geometry, load_servos

    data = yaml.safe_load(HUMAN.read_text())
    neuron = data["network"]["neurons"][0]["name"]
    data.update(format_version=2, inputs={"sensors": [{"name": "left_foot", "pulse": {"edge": "rising", "ticks": 3,
                                                                                      "amplitude": {neuron: 3000.0}}},
                                                      {"name": "drive", "gain": {neuron: 0.0}}]})
    path = tmp_path / "closed_loop.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    out = tmp_path / "o"
    assert main(["physics", str(path), "--out", str(out), "--duration", "2", "--frequency", "1.5", "--no-video",
                 "--adc-noise", "1", "--sensor-seed", "4", "--drive", "0.5"]) == 0
    verdict = json.loads((out / "verdict.json").read_text())
    assert verdict["loop"] == "closed" and verdict["closed_loop"]["inputs"] == ["left_foot", "drive"]
    assert verdict["closed_loop"]["adc_noise_counts"] == 1.0 and verdict["closed_loop"]["drive"] == 0.5
    rec = read_mcap(out / "physics.mcap")
    assert (rec.scalars["/physics/sensors"].values["drive"] == 0.5).all() and rec.metadata["loop"] == "closed"
    # the recorded commands are the library's closed loop with the same settings (not the open-loop ticks)
    cfg = yaml.safe_load(Path("config/config.yaml").read_text())["physics"]
    sim = Simulator(load_geometry(cfg["geometry"]), load_servos(cfg["servos"], cfg["supply_v"]),
                    settings_from_config(cfg, pitch="locked"))
    loop = run_closed_loop(sim, load_controller(path), duration_s=2.0, sensors=SensorSettings(adc_noise_counts=1.0, seed=4),
                           drive=0.5, fall_hip_height_m=cfg["fall_hip_height_m"], fall_pitch_rad=np.radians(cfg["fall_pitch_deg"]))
    recorded = rec.scalars["/physics/commands"].values["left_hip"]
    np.testing.assert_allclose(recorded, loop.commands.joint("left_hip"), atol=1e-6)
    open_loop = make_instance(load_controller(HUMAN), "reference").run(len(recorded)).commands_deg[:, 0]
    assert np.abs(recorded - open_loop).max() > 1.0
    assert main(["physics", str(HUMAN), "--out", str(tmp_path / "o2"), "--duration", "2", "--drive", "1"]) == 2
    assert "--drive" in capsys.readouterr().err and not (tmp_path / "o2").exists()
