"""Gaits for the physics: joint-command CSVs turned into `Commands` long enough to walk on.

The pipeline's gait CSVs (results/canonical/<f>hz.csv, results/human/combined.csv) hold a
few periods of 20 ms joint angles: columns time_s and <joint>_deg (or <joint>) for
left_hip, left_knee, right_hip, right_knee. A physics run needs >= 10 s, so the last whole
period in the file is repeated: the angles are interpolated periodically in phase (the
period rarely is a whole number of 20 ms ticks, e.g. 1.5 Hz = 33.3 ticks). Time runs on
from the start of that period, so a recording of the run shares the spikes' timeline.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cpg.errors import UserError
from cpg.robot import JOINTS
from cpg.sim.backends import make_instance

from .simulate import Commands


def read_gait_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """(time_s (N,), angles (N, 4) in JOINTS order) from a gait CSV."""
    import pandas as pd

    try:
        df = pd.read_csv(path)
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise UserError(f"{path}: cannot read gait CSV ({exc})") from None
    if "time_s" not in df.columns:
        raise UserError(f"{path}: gait CSV has no time_s column")
    columns = []
    for joint in JOINTS:
        name = next((c for c in (f"{joint}_deg", joint) if c in df.columns), None)
        if name is None:
            raise UserError(f"{path}: gait CSV has no column {joint}_deg (or {joint})")
        columns.append(name)
    values = df[["time_s", *columns]].apply(pd.to_numeric, errors="coerce").to_numpy(dtype=np.float64)
    bad = np.argwhere(~np.isfinite(values))
    if len(bad):
        row, col = bad[0]
        raise UserError(f"{path}: row {row + 2}, column {(['time_s'] + columns)[col]!r} is not a finite number")
    if len(values) < 2 or np.any(np.diff(values[:, 0]) <= 0):
        raise UserError(f"{path}: time_s must have at least two rows and increase")
    return values[:, 0], values[:, 1:]


def periodic_commands(t_s: np.ndarray, angles: np.ndarray, frequency_hz: float, duration_s: float,
                      tick_s: float = 0.02) -> Commands:
    """The last whole period of (t_s, angles) repeated for `duration_s` on the `tick_s` grid."""
    if not (np.isfinite(frequency_hz) and frequency_hz > 0):
        raise UserError(f"gait: frequency must be a positive number of Hz, got {frequency_hz!r}")
    period = 1.0 / frequency_hz
    t_end = t_s[-1] + (t_s[-1] - t_s[-2])  # the last sample holds until the next tick
    if t_end - t_s[0] < period - 1e-9:
        raise UserError(f"gait: {t_end - t_s[0]:.3f} s of samples is less than one period ({period:.3f} s)")
    start = t_end - period
    keep = t_s >= start - 1e-9
    phase = (t_s[keep] - start) / period
    n = int(round(duration_s / tick_s))
    out_phase = (np.arange(n) * tick_s / period) % 1.0
    out = np.stack([np.interp(out_phase, phase, angles[keep, j], period=1.0) for j in range(angles.shape[1])], axis=1)
    return Commands(out, tick_s, t0_s=float(start))


def gait_commands(path: str | Path, frequency_hz: float, duration_s: float, tick_s: float = 0.02) -> Commands:
    t, angles = read_gait_csv(path)
    return periodic_commands(t, angles, frequency_hz, duration_s, tick_s)


def reshape_readout(commands: Commands, frequency_hz: float, *, hip_amplitude: float = 1.0,
                    knee_flexion: float = 1.0, knee_shift_periods: float = 0.0) -> Commands:
    """The same gait through a re-tuned readout (the physics GA's genes, `cpg.physics.search`).

    - ``hip_amplitude``: the hips' scaling range about its midpoint times this factor (the
      readout's `range_deg` of the hips widened or narrowed: the scaled angle is affine in it);
    - ``knee_flexion``: the knees' flexion 180 - knee times this factor (the knee range's
      lower end moved, 180 = straight kept);
    - ``knee_shift_periods``: the knee commands delayed by this fraction of a period (a
      longer or shorter filter lag), by periodic interpolation.
    """
    a = commands.angles_deg.copy()
    period_ticks = 1.0 / frequency_hz / commands.tick_s
    for joint in JOINTS:
        j = JOINTS.index(joint)
        if joint.endswith("hip"):
            mid = 0.5 * (a[:, j].max() + a[:, j].min())
            a[:, j] = mid + hip_amplitude * (a[:, j] - mid)
        else:
            if knee_shift_periods:
                k = np.arange(len(a), dtype=np.float64)
                first = k < period_ticks  # commands start at phase 0 (`periodic_commands`)
                if first.sum() >= len(a):
                    raise UserError("reshape_readout: the commands must span more than one period")
                a[:, j] = np.interp((k - knee_shift_periods * period_ticks) % period_ticks, k[first], a[first, j],
                                    period=period_ticks)
            a[:, j] = 180.0 - knee_flexion * (180.0 - a[:, j])
    return Commands(a, commands.tick_s, commands.t0_s)


def controller_commands(path: str | Path, duration_s: float, backend: str = "numba") -> Commands:
    """`duration_s` of commands from a controller file, one `instance.tick()` per servo tick.

    The physics consumes the controller exactly as the robot would: the instance starts from
    the file's start-up state and each tick's clamped command is the servo target for the
    next tick. Command k is stamped (k + 1) * servo_tick_s (docs/controller.md), which is
    where it starts to act.
    """
    from cpg.model.controller import load_controller

    ctl = load_controller(path)
    names = ctl.joint_names
    missing = [j for j in JOINTS if j not in names]
    if missing:
        raise UserError(f"{path}: controller has no joint(s) {', '.join(missing)} (it has {', '.join(names)})")
    n = int(round(duration_s / ctl.servo_tick_s))
    if n < 1:
        raise UserError(f"{path}: {duration_s!r} s is less than one servo tick")
    inst = make_instance(ctl, backend=backend)
    order = [names.index(j) for j in JOINTS]
    rows = np.array([inst.tick().commands_deg[order] for _ in range(n)])
    return Commands(rows, ctl.servo_tick_s, t0_s=ctl.servo_tick_s)


def load_gait(kind: str, path: str | Path, frequency_hz: float, duration_s: float, tick_s: float = 0.02,
              backend: str = "numba") -> Commands:
    """Commands of a gait given as a controller file (``kind`` "controller") or a 20 ms CSV ("csv")."""
    if kind == "controller":
        return controller_commands(path, duration_s, backend)
    if kind == "csv":
        return gait_commands(path, frequency_hz, duration_s, tick_s)
    raise UserError(f"gait source must be 'controller' or 'csv', got {kind!r}")
