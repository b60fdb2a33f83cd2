"""The stages' typed settings (issue 25 item 3): built once from the validated config at the script boundary, every
field the config's value (types kept: the JSON outputs print what the YAML said)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from cpg.errors import UserError
from cpg.model.readout import FilterParams
from cpg.protocols.canonical_runs import CanonicalSettings
from cpg.protocols.human.settings import HumanSettings
from cpg.protocols.config import load_config


def test_settings_are_the_configs_values():
    config = load_config("config/config.yaml")
    can = config["canonical"]
    s = CanonicalSettings.from_config(config)
    assert s.frequencies_hz == tuple(can["frequencies_hz"])
    assert (s.settle_periods, s.check_periods, s.output_periods) == (can["settle_periods"], can["check_periods"], can["output_periods"])
    assert type(s.settle_periods) is type(can["settle_periods"])  # 2 stays 2, not 2.0
    assert s.network_filter == FilterParams(**can["network_filter"])
    assert s.grid.fc2_hz[0] == can["filter_tuning"]["fc2_hz"]["min"] and s.grid.fc2_hz[-1] == can["filter_tuning"]["fc2_hz"]["max"]
    assert s.tick_s == config["controller"]["servo_tick_s"]
    assert s.limits.of("left_knee", (150.0, 160.0)) == tuple(config["controller"]["joint_limits_deg"]["knee"])
    assert s.analysis == {"settle_periods": can["settle_periods"], "check_periods": can["check_periods"]}
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.filters = "table15"


def test_a_bad_filter_grid_is_a_one_line_error():
    config = load_config("config/config.yaml")
    config["canonical"]["filter_tuning"] = {"fc2_hz": {"min": 1.0}, "A": [0], "B": [0]}
    with pytest.raises(UserError, match="filter tuning grid: needs fc2_hz"):
        CanonicalSettings.from_config(config)


def test_human_settings_are_the_configs_values():
    config = load_config("config/config.yaml")
    hu = config["human"]
    s = HumanSettings.from_config(config)
    assert (s.leg, s.frequency_hz, s.sample_spacing_s) == (hu["leg"], hu["frequency_hz"], hu["sample_spacing_s"])
    assert s.hco.frequency_hz == pytest.approx(hu["frequency_hz"])
    assert s.initial.shape == (20,) and np.all(np.isfinite(s.initial))  # table16's 20 genes
    assert s.servo_tick_s == config["controller"]["servo_tick_s"]
    period = 1.0 / s.frequency_hz  # warm start: warm_start_periods periods, rounded up to a tick
    expected = int(np.ceil(config["controller"]["warm_start_periods"] * period / s.servo_tick_s - 1e-9))
    assert s.warm_start_ticks(period) == (None if config["controller"]["startup"] == "cold" else expected)
