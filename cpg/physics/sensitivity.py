"""Sensitivity of the verdict numbers to every assumed parameter of the model (each at 0.5x and 2x).

The assumed parameters are the `PhysicsSettings` fields the thesis does not give
(`ASSUMED`); each run changes one of them and keeps the rest, so a row says what that one
number moves: speed, flight beyond the kinematic need, slip, saturation, fall, the verdict.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any, Mapping, Sequence

from cpg.robot import Geometry, Servo

from .evaluate import evaluate_commands
from .model import PhysicsSettings
from .simulate import Commands, Simulator

#: the model's assumptions (docs/physics.md gives each one's source or reason)
ASSUMED = ("friction", "contact_timeconst_s", "contact_dampratio", "pole_length_m", "pole_mass_kg", "torso_mass_kg",
           "torso_depth_m", "foot_length_m", "foot_height_m", "full_drive_error_deg", "deadband_deg", "gear_play_deg",
           "motor_time_constant_s", "servo_damping_ratio")


def recording_sample(rows: Sequence[Mapping[str, Any]], which: str) -> list[int]:
    """Indices of the runs to record: ``all``, ``none``, or ``sample``: the base run and the one whose flight beyond
    the kinematic need moves most from it (a recording costs more CPU than its run)."""
    if which == "all":
        return list(range(len(rows)))
    if which == "none" or not rows:
        return []
    moved = [abs(r["flight_excess_pp"] - rows[0]["flight_excess_pp"]) for r in rows[1:]]
    return [0] + ([1 + int(max(range(len(moved)), key=moved.__getitem__))] if moved else [])


def recording_name(row: Mapping[str, Any]) -> str:
    """'base' or '<parameter>_x<factor>' (a file name)."""
    return "base" if row["parameter"] == "(base)" else f"{row['parameter']}_x{row['factor']:g}"


def _row(parameter: str, factor: float, value: float, run) -> dict[str, Any]:
    m, v = run.metrics, run.verdict
    return {"parameter": parameter, "factor": factor, "value": value, "speed_m_s": m["speed_m_s"],
            "speed_fraction": m["speed_fraction_of_ideal"], "flight_excess_pp": m["flight_excess_pp"],
            "flight_excess_ballistic_pp": m["flight_excess_ballistic_pp"], "slip_per_m": m["slip_per_m"],
            "saturation_pct": m["saturation_pct"], "fell": m["fell"],
            "walks": v["walks"], "failed": v["failed"]}


def sensitivity(geo: Geometry, servos: Mapping[str, Servo], settings: PhysicsSettings, commands: Commands,
                frequency_hz: float, cfg: Mapping[str, Any], parameters: Sequence[str] = ASSUMED,
                factors: Sequence[float] = (0.5, 2.0), progress=None, on_run=None) -> list[dict[str, Any]]:
    """The base run (factor 1) and one run per parameter and factor; ``cfg`` is the config section ``physics``.

    ``on_run(row, trajectory)`` sees every run (the recordings pick from there)."""
    base = evaluate_commands(Simulator(geo, servos, settings), commands, frequency_hz, geo, servos, cfg)
    rows = [_row("(base)", 1.0, float("nan"), base)]
    if on_run is not None:
        on_run(rows[-1], base.trajectory)
    for name in parameters:
        for factor in factors:
            value = getattr(settings, name) * factor
            run = evaluate_commands(Simulator(geo, servos, replace(settings, **{name: value})), commands, frequency_hz,
                                    geo, servos, cfg)
            rows.append(_row(name, factor, value, run))
            if on_run is not None:
                on_run(rows[-1], run.trajectory)
            if progress:
                progress(rows[-1])
    return rows
