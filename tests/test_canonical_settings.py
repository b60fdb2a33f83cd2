"""The Canonical run rules' typed settings (issue 25 item 3): built once from the validated config, every field
the config's value (types kept: the JSON outputs print what the YAML said)."""

from __future__ import annotations

import dataclasses

import pytest

from cpg.errors import UserError
from cpg.model.readout import FilterParams
from cpg.protocols.canonical_runs import CanonicalSettings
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
