"""The pipeline config checked for the stages: the schema, then what a schema cannot say.

`check_pipeline_config` runs in ``workflow/rules/common.smk`` before Snakemake plans a single
job, so ``snakemake -n`` refuses exactly what the real run would refuse. Reading, layering and
the schema are `cpg.io.config`'s; the cross-field check (`cross_check`) runs each stage's own
check, one module per stage in this package: `half_centre`, `ga_stages` (stages 1 and 2),
`canonical`, `recording` (and the gait cycle), `human` (and the servo tick), `firmware`, `physics`,
`hardware`; `checks` holds what they share (`Checks`: a frequency the step can represent, a
cut-off below Nyquist, a window in order, a run that fits in memory; the named sizes). The modules
import nothing heavy (no numba), so a dry run stays fast. docs/input_checks.md lists every check.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Iterable, Mapping

from cpg.io.config import DEFAULT_CONFIG, DEFAULT_SCHEMA, Sources, _walk, check_data_files, read_config, read_layers, validate_schema
from cpg.protocols.config import canonical, firmware, ga_stages, half_centre, hardware, human, physics, recording
from cpg.protocols.config.checks import (
    CANONICAL_NEURONS, HUMAN_COMBINED_NEURONS, MEMORY_FRACTION, MIN_FREQUENCY_HZ, MIN_STEPS_PER_PERIOD,
    TRACE_BYTES_PER_NEURON_STEP, Checks,
)
from cpg.protocols.config.firmware import FIRMWARE_MAX_UPDATES

__all__ = ["CANONICAL_NEURONS", "FIRMWARE_MAX_UPDATES", "HUMAN_COMBINED_NEURONS", "MEMORY_FRACTION", "MIN_FREQUENCY_HZ",
           "MIN_STEPS_PER_PERIOD", "TRACE_BYTES_PER_NEURON_STEP", "Checks", "check_human_start", "check_pipeline_config",
           "cross_check", "load_config", "validate_config"]

#: The stages' checks in the order they run (the first failure is the one reported).
STAGE_CHECKS = (half_centre.check, ga_stages.check_bounds, ga_stages.check, canonical.check, recording.check, human.check,
                firmware.check, physics.check, hardware.check, canonical.check_tables)

check_human_start = human.check_start


def validate_config(config: Mapping[str, Any], schema_path: str | Path = DEFAULT_SCHEMA,
                    source: str | Sources = DEFAULT_CONFIG) -> None:
    """Schema and cross-field check; raise `UserError` naming the first (deepest-path) problem."""
    validate_schema(config, schema_path, source)
    cross_check(config, source)


def load_config(path: str | Path, schema_path: str | Path = DEFAULT_SCHEMA) -> dict[str, Any]:
    """Read and check one config file."""
    config = read_config(path)
    validate_config(config, schema_path, source=str(path))
    return config


def check_pipeline_config(default_path: str | Path = DEFAULT_CONFIG, configfiles: Iterable[str | Path] = (),
                          overrides: Mapping[str, Any] | None = None,
                          schema_path: str | Path = DEFAULT_SCHEMA) -> dict[str, Any]:
    """The config Snakemake runs with (`cpg.io.config.read_layers`), checked. Returns the merged config."""
    merged, sources = read_layers(default_path, configfiles, overrides)
    validate_config(merged, schema_path, sources)
    check_data_files(merged, sources)
    check_human_start(merged, sources)
    return merged


def cross_check(config: Mapping[str, Any], source: str | Sources = DEFAULT_CONFIG) -> None:
    """What the schema cannot say (every number finite, then each stage's check); assumes the config already matches the schema."""
    c = Checks(source)
    for path, value in _walk(config, []):
        if isinstance(value, float) and not math.isfinite(value):
            raise c.fail(path, f"{value!r} is not a finite number")
    for check in STAGE_CHECKS:
        check(config, c)
