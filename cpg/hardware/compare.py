"""Plan against reality: per joint deviation, lag, tick jitter, lost and late samples.

Samples are matched to the plan by tick (t / 20 ms), never interpolated: a tick the robot
did not report is missing from the comparison and counted as lost. Lag is the shift (in
ticks, refined to a fraction by a parabola through the best three) that maximises the
correlation of the measured angle with the plan.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from cpg.errors import UserError

from . import protocol as p
from .plan import TICK_S

MAX_LAG_TICKS = 15
LATE_AFTER_TICKS = 2  # a sample arriving more than 2 ticks behind its schedule is late


@dataclass
class JointComparison:
    rms_deg: float
    max_deg: float
    lag_ms: float
    rms_after_lag_deg: float
    commanded_rms_deg: float
    commanded_max_deg: float


@dataclass
class Comparison:
    joints: dict[str, JointComparison]
    samples: int
    expected: int
    lost: int
    gaps: int
    late: int | None
    rate_hz: float | None
    firmware_late_us_mean: float
    firmware_late_us_max: float
    arrival_jitter_ms: float | None
    overruns: int
    complete: bool = True  # the run ran its planned duration (the recording's metadata says so)
    ended: str = "duration"  # why it ended
    planned: int | None = None  # ticks the run was planned for
    lost_unmarked: int = 0  # missing ticks that no gap event accounts for
    duplicates: int = 0  # samples received twice (dropped by the host)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["joints"] = {j: asdict(c) for j, c in self.joints.items()}
        return d


def _by_tick(t: np.ndarray) -> np.ndarray:
    return np.rint(np.asarray(t) / TICK_S).astype(np.int64)


def lag_ticks(plan: np.ndarray, measured: np.ndarray, max_lag: int = MAX_LAG_TICKS) -> float:
    """Shift of `measured` behind `plan` (both on one tick grid, NaN = missing) by cross-correlation."""
    scores = np.full(max_lag + 1, -np.inf)
    for lag in range(min(max_lag, len(plan) - 1) + 1):  # a run shorter than max_lag has fewer shifts
        a, b = plan[: len(plan) - lag], measured[lag:]
        ok = np.isfinite(a) & np.isfinite(b)
        if ok.sum() < 3:
            continue
        a, b = a[ok] - a[ok].mean(), b[ok] - b[ok].mean()
        denom = np.sqrt((a * a).sum() * (b * b).sum())
        scores[lag] = (a * b).sum() / denom if denom > 0 else -np.inf
    best = int(np.argmax(scores))
    if 0 < best < max_lag and np.all(np.isfinite(scores[best - 1: best + 2])):
        y0, y1, y2 = scores[best - 1: best + 2]
        curve = y0 - 2 * y1 + y2
        if curve < 0:
            return best + 0.5 * (y0 - y2) / curve
    return float(best)


def compare_runs(sim_path: str | Path, hw_path: str | Path) -> Comparison:
    """Compare a plan/simulation recording (joints) with a hardware run (a run directory or its run.mcap)."""
    from cpg.record import read_mcap

    hw_path = Path(hw_path)
    run_dir = hw_path if hw_path.is_dir() else hw_path.parent
    hw = read_mcap(hw_path / "run.mcap" if hw_path.is_dir() else hw_path)
    sim = read_mcap(sim_path)
    if hw.source != "hardware":
        raise UserError(f"{hw.path}: source {hw.source!r}, not a hardware run")
    _same_plan(sim, hw)
    if sim.joints is None or hw.joints is None:
        raise UserError(f"{sim.path if sim.joints is None else hw.path}: no joint angles recorded")
    link = hw.scalars.get("/hardware/link")
    running = link.values["state"] != p.STATE_IDLE if link is not None else np.ones(len(hw.joints.t), bool)
    if not running.any():
        raise UserError(f"{hw.path}: the robot never ran (every sample is idle)")
    hw_ticks_all = _by_tick(hw.joints.t)
    hw_ticks = hw_ticks_all[running]  # deviations while running: after STOP the legs straighten on purpose
    sim_ticks = _by_tick(sim.joints.t)
    n = int(hw_ticks_all.max()) + 1
    grid_plan = np.full((n, len(p.JOINTS)), np.nan)
    grid_meas = np.full((n, len(p.JOINTS)), np.nan)
    grid_cmd = np.full((n, len(p.JOINTS)), np.nan)
    inside = (sim_ticks >= 0) & (sim_ticks < n)
    commanded = hw.scalars.get("/hardware/commanded")
    for k, j in enumerate(p.JOINTS):
        if j not in sim.joints.values:
            raise UserError(f"{sim.path}: no joint {j!r}")
        grid_plan[sim_ticks[inside], k] = sim.joints.values[j][inside]
        grid_meas[hw_ticks, k] = hw.joints.values[j][running]
        if commanded is not None:
            grid_cmd[hw_ticks, k] = commanded.values[j][running]
    joints = {}
    for k, j in enumerate(p.JOINTS):
        d = grid_meas[:, k] - grid_plan[:, k]
        ok = np.isfinite(d)
        if not ok.any():
            raise UserError(f"{sim.path} and {hw.path}: no common ticks for {j}")
        lag = lag_ticks(grid_plan[:, k], grid_meas[:, k])
        shift = int(round(lag))
        dl = grid_meas[shift:, k] - grid_plan[: n - shift, k]
        dc = grid_cmd[:, k] - grid_plan[:, k]
        okc = np.isfinite(dc)
        joints[j] = JointComparison(
            float(np.sqrt(np.mean(d[ok] ** 2))), float(np.abs(d[ok]).max()), lag * TICK_S * 1e3,
            float(np.sqrt(np.nanmean(dl ** 2))),
            float(np.sqrt(np.mean(dc[okc] ** 2))) if okc.any() else float("nan"),
            float(np.abs(dc[okc]).max()) if okc.any() else float("nan"))
    gaps = hw.scalars.get("/hardware/gaps")
    late_us = link.values["late_us"] if link is not None else np.zeros(1)
    overruns = int(link.values["overruns"].max() - link.values["overruns"].min()) if link is not None else 0
    # lost samples are counted from the ticks themselves; the gap events only say why
    span = int(hw_ticks_all.max() - hw_ticks_all.min() + 1)
    received = np.unique(hw_ticks_all)
    lost = span - len(received)
    n_gaps = int(np.count_nonzero(np.diff(received) > 1))
    marked = int(gaps.values["lost_samples"].sum()) if gaps is not None else 0
    late = rate = jitter = None
    samples_csv = run_dir / "samples.csv"
    if samples_csv.exists():
        from .journal import read_journal

        s = read_journal(run_dir).samples
        if len(s["tick"]) > 2:
            arrival = s["host_time_s"] - s["tick"] * TICK_S
            late = int(np.sum(arrival - arrival.min() > LATE_AFTER_TICKS * TICK_S))
            rate = float((len(s["tick"]) + lost - 1) / (s["host_time_s"][-1] - s["host_time_s"][0]))
            jitter = float(np.std(np.diff(s["host_time_s"])[np.diff(s["tick"]) == 1]) * 1e3)
    meta = hw.metadata
    planned_s = meta.get("planned_duration_s")
    try:
        planned = int(round(float(planned_s) / TICK_S)) if planned_s not in (None, "None") else None
    except ValueError:
        planned = None
    return Comparison(joints, len(hw_ticks_all), span, lost, n_gaps, late, rate, float(np.mean(late_us)),
                      float(np.max(late_us)), jitter, overruns, complete=meta.get("complete", "true") != "false",
                      ended=meta.get("ended", "duration"), planned=planned, lost_unmarked=max(0, lost - marked),
                      duplicates=int(meta.get("duplicates", 0) or 0))


def _same_plan(sim, hw) -> None:
    """Refuse a plan and a run of different controllers (or tables): their files' sha256 differ."""
    ran = hw.metadata.get("plan_sha256", "none")
    planned = sim.metadata.get("plan_sha256", sim.metadata.get("controller_sha256", "none"))
    if "none" not in (ran, planned) and ran != planned:
        raise UserError(f"{sim.path} and {hw.path}: a plan and a run of different controllers "
                        f"(sha256 {planned[:12]} vs {ran[:12]} of {hw.metadata.get('plan', 'the run plan')!r}); "
                        "compare a run with its own plan.mcap or a recording of the same controller file")


def plot_comparison(sim_path, hw_path, png: str | Path, title: str = "", zoom_s: float = 1.0) -> None:
    """Plan, commanded and measured angle per joint (the thesis' plan-vs-ADC plots); gaps marked.

    One row per joint: the whole run on the left, `zoom_s` from the middle of the run on the
    right, where the servos' tens of milliseconds of lag behind the command can be seen."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from cpg.record import read_mcap

    hw_path = Path(hw_path)
    hw = read_mcap(hw_path / "run.mcap" if hw_path.is_dir() else hw_path)
    sim = read_mcap(sim_path)
    commanded = hw.scalars.get("/hardware/commanded")
    gaps = hw.scalars.get("/hardware/gaps")
    end = float(hw.joints.t.max())
    z0 = max(0.0, end / 2 - zoom_s / 2)
    z1 = min(end, z0 + zoom_s)
    fig, axes = plt.subplots(len(p.JOINTS), 2, figsize=(12, 2.3 * len(p.JOINTS)), sharex="col",
                             gridspec_kw={"width_ratios": [2, 1]})
    for row, j in zip(axes, p.JOINTS):
        for ax, (x0, x1) in zip(row, ((0.0, end), (z0, z1))):
            ax.plot(sim.joints.t, sim.joints.values[j], color="0.6", lw=2.5, label="plan")
            if commanded is not None:
                ax.plot(commanded.t, commanded.values[j], color="tab:blue", lw=1, label="commanded")
            ax.plot(hw.joints.t, hw.joints.values[j], ".", color="tab:red", ms=2.5 if x1 - x0 > 2 else 4,
                    label="measured (ADC)")
            if gaps is not None:
                for tg, nl in zip(gaps.t, gaps.values["lost_samples"]):
                    ax.axvspan(tg - nl * TICK_S, tg, color="orange", alpha=0.3, lw=0)
            ax.set_xlim(x0, x1)
        row[0].axvspan(z0, z1, color="0.9", zorder=0, lw=0)
        row[0].set_ylabel(f"{j.replace('_', ' ')}\n(deg)")
    axes[0, 0].set_title("whole run (the grey band is enlarged on the right)", fontsize=10)
    axes[0, 1].set_title(f"{z1 - z0:g} s enlarged: the measured angle lags the command", fontsize=10)
    axes[-1, 0].set_xlabel("time since start (s)")
    axes[-1, 1].set_xlabel("time since start (s)")
    axes[0, 0].legend(loc="upper right", fontsize=8, ncol=3)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    png = Path(png)
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=110)
    plt.close(fig)


def format_comparison(c: Comparison) -> str:
    lines = ["joint        rms(deg)  max(deg)  lag(ms)  rms@lag  cmd-rms  cmd-max"]
    for j, v in c.joints.items():
        lines.append(f"{j:<12} {v.rms_deg:8.2f}  {v.max_deg:8.2f}  {v.lag_ms:7.1f}  {v.rms_after_lag_deg:7.2f}"
                     f"  {v.commanded_rms_deg:7.3f}  {v.commanded_max_deg:7.3f}")
    rate = f"{c.rate_hz:.2f} Hz" if c.rate_hz is not None else "n/a"
    lines.append(f"samples {c.samples} of {c.expected}, lost {c.lost} in {c.gaps} gaps, late {c.late}, rate {rate}, "
                 f"firmware tick lateness mean {c.firmware_late_us_mean:.0f} us max {c.firmware_late_us_max:.0f} us, "
                 f"arrival jitter {c.arrival_jitter_ms if c.arrival_jitter_ms is None else round(c.arrival_jitter_ms, 2)} ms, "
                 f"overruns {c.overruns}")
    if c.lost_unmarked:
        lines.append(f"WARNING: {c.lost_unmarked} missing sample(s) carry no gap event (the recording did not mark them)")
    if c.duplicates:
        lines.append(f"duplicates {c.duplicates} (received twice, kept once)")
    if not c.complete:
        planned = f" of the {c.planned} planned" if c.planned is not None else ""
        lines.append(f"INCOMPLETE run: {c.expected} ticks{planned}; it ended: {c.ended}")
    return "\n".join(lines)
