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


# --------------------------------------------------------------------------- plan, physics, robot (issue 23 item 4)
#
# The three recordings of one controller are read by the standard topics only (docs/recordings.md): the
# angles on /joints/commanded and /joints/measured (foxglove.JointStates, rad), the foot switches on
# /sensors/switches; so a plan, a physics-only run and a robot run (the virtual RedBot or the RedBot) are
# compared by the same code in the same units. Samples are matched by tick (t / 20 ms), as above.

#: the standard topics each kind of recording must carry
NEEDS = {"plan": ("/joints/commanded",), "physics": ("/joints/commanded", "/joints/measured", "/sensors/switches"),
         "robot": ("/joints/commanded", "/joints/measured", "/sensors/switches")}
FEET = ("left_foot", "right_foot")


def _varint(buf: bytes, i: int) -> tuple[int, int]:
    shift = value = 0
    while True:
        b = buf[i]
        i += 1
        value |= (b & 0x7F) << shift
        shift += 7
        if not b & 0x80:
            return value, i


def _fields(buf: bytes):
    """(field number, wire type, value) of a protobuf message: varints as int, 64-bit as bytes, length-delimited as bytes."""
    i = 0
    while i < len(buf):
        key, i = _varint(buf, i)
        number, wire = key >> 3, key & 7
        if wire == 0:
            value, i = _varint(buf, i)
        elif wire == 1:
            value, i = buf[i:i + 8], i + 8
        elif wire == 2:
            n, i = _varint(buf, i)
            value, i = buf[i:i + n], i + n
        elif wire == 5:
            value, i = buf[i:i + 4], i + 4
        else:
            raise ValueError(f"protobuf wire type {wire} not expected in foxglove.JointStates")
        yield number, wire, value


def decode_joint_states(data: bytes) -> dict[str, float]:
    """One foxglove.JointStates message -> {joint name: position (rad)} (JointStates.joints = 2; JointState.name = 1,
    position = 2, a double); written by foxglove-sdk, which has no decoder, so it is read here by the wire format."""
    out = {}
    for number, _, value in _fields(data):
        if number == 2:
            name, position = None, float("nan")
            for n, wire, v in _fields(value):
                if n == 1:
                    name = v.decode()
                elif n == 2 and wire == 1:
                    position = float(np.frombuffer(v, "<f8")[0])
            out[name] = position
    return out


@dataclass
class Body:
    """A recording read by its standard topics: angles in deg (RedBot conventions), time in s since the start."""

    path: str
    metadata: dict
    joints: dict[str, tuple[np.ndarray, dict[str, np.ndarray]]]  # role -> (t, {joint: deg})
    switches: tuple[np.ndarray, dict[str, np.ndarray]] | None  # (t, {switch: 0/1})


def read_standard(path: str | Path, needs: tuple[str, ...]) -> Body:
    """The standard topics of a recording; a one-line UserError names the first topic in `needs` it lacks."""
    from mcap.reader import make_reader

    from cpg.record import read_mcap

    rec = read_mcap(path)  # the metadata, the sensors, and the readable-file check
    found: dict[str, list] = {}
    with open(path, "rb") as stream:
        for _, channel, message in make_reader(stream).iter_messages(topics=["/joints/commanded", "/joints/measured"]):
            found.setdefault(channel.topic, []).append((message.log_time, decode_joint_states(message.data)))
    for topic in needs:
        if topic not in found and topic not in rec.sensors:
            raise UserError(f"{path}: no {topic} recorded (a {rec.source} recording; the standard topics are in docs/recordings.md)")
    joints = {}
    for topic, rows in found.items():
        t = (np.array([ns for ns, _ in rows], dtype=np.int64) - rec.start_ns) / 1e9
        joints[topic.rsplit("/", 1)[1]] = (t, {j: np.degrees([r[j] for _, r in rows]) for j in p.JOINTS})
    s = rec.sensors.get("/sensors/switches")
    return Body(str(path), rec.metadata, joints, None if s is None else (s.t, s.values))


def _controller_sha(meta: dict) -> str | None:
    for key in ("plan_sha256", "controller_sha256"):
        if meta.get(key, "none") not in ("none", "", None):
            return meta[key]
    return None


def same_controller(*bodies: Body) -> None:
    """Refuse recordings of different controllers: the sha256 of the controller in their metadata differ (where recorded)."""
    known = [(b.path, _controller_sha(b.metadata)) for b in bodies if _controller_sha(b.metadata)]
    for path, sha in known[1:]:
        if sha != known[0][1]:
            raise UserError(f"{known[0][0]} and {path}: recordings of different controllers (sha256 {known[0][1][:12]} vs "
                            f"{sha[:12]}); compare three runs of one controller file")


def _grid(t: np.ndarray, values: dict[str, np.ndarray], n: int) -> np.ndarray:
    """(n, joints) on the tick grid, NaN where no sample."""
    g = np.full((n, len(p.JOINTS)), np.nan)
    k = _by_tick(t)
    ok = (k >= 0) & (k < n)
    for i, j in enumerate(p.JOINTS):
        g[k[ok], i] = np.asarray(values[j])[ok]
    return g


def _rms(d: np.ndarray) -> float:
    ok = np.isfinite(d)
    return float(np.sqrt(np.mean(d[ok] ** 2))) if ok.any() else float("nan")


def touchdowns(t: np.ndarray, closed: np.ndarray, debounce_s: float, settle_s: float) -> int:
    """Touch-downs of one foot switch after `settle_s`: openings shorter than `debounce_s` are chatter, not steps."""
    from cpg.physics.metrics import debounced

    c = debounced(np.asarray(closed, bool)[:, None], TICK_S, debounce_s)[:, 0]
    on = np.flatnonzero(c[1:] & ~c[:-1]) + 1
    return int(np.count_nonzero(np.asarray(t)[on] >= settle_s))


def period_s(t: np.ndarray, hip: np.ndarray) -> float:
    """The gait's period: the mean spacing of the left hip's upward crossings of its mean."""
    x = np.asarray(hip, float) - np.nanmean(hip)
    up = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    if len(up) < 2:
        raise UserError("three-way comparison: the plan's left hip crosses its mean fewer than twice (no gait period)")
    return float(np.mean(np.diff(np.asarray(t)[up])))


def three_way(plan: str | Path, physics: str | Path, robot: str | Path, *, debounce_s: float = 0.03, settle_s: float = 1.0,
              hip_heights: dict[str, np.ndarray] | None = None, fall_hip_height_m: float = 0.1) -> list[dict]:
    """Plan, physics-only run and robot run of one controller, as rows (quantity, item, plan, physics, robot).

    Tracking: RMS of measured - commanded of each body; body vs body: RMS of the robot's measured angle
    minus the physics run's, each shifted by its time base (the whole-run lag of its commands behind the
    plan, whole ticks: a physics recording's commands start at `Commands.t0_s`, a robot's at START);
    timing: the lag of each body's commands behind the plan's over the first and the last third of the
    common run (the drift is their difference); steps: foot-switch touch-downs per period after
    `settle_s`; falls: the lowest hip height (`hip_heights`: source -> heights over the run, the plant's
    record) below `fall_hip_height_m` (config physics.fall_hip_height_m)."""
    bodies = {"plan": read_standard(plan, NEEDS["plan"]), "physics": read_standard(physics, NEEDS["physics"]),
              "robot": read_standard(robot, NEEDS["robot"])}
    same_controller(*bodies.values())
    n = int(min(_by_tick(b.joints["commanded"][0]).max() for b in bodies.values())) + 1
    if n < 9:
        raise UserError(f"{robot}: fewer than 9 common ticks with the plan and the physics run")
    cmd = {k: _grid(*b.joints["commanded"], n) for k, b in bodies.items()}
    meas = {k: _grid(*b.joints["measured"], n) for k, b in bodies.items() if "measured" in b.joints}
    rows = []

    def row(quantity, item, unit, **values):
        rows.append({"quantity": quantity, "item": item, "unit": unit,
                     **{k: values.get(k, "") for k in ("plan", "physics", "robot", "robot_vs_physics")}})

    # each body's time base against the plan's: the whole-run lag of its commands (ticks), by which the bodies are
    # aligned before they are compared with the plan and with each other (the drift rows below are not aligned)
    offset = {k: int(round(float(np.median([lag_ticks(cmd["plan"][:, i], cmd[k][:, i]) for i in range(len(p.JOINTS))]))))
              for k in ("physics", "robot")}

    def aligned(grid, k):
        out = np.full_like(grid, np.nan)
        out[: n - offset[k]] = grid[offset[k]:]
        return out

    row("time base: commands' lag behind the plan (whole run)", "", "ticks", physics=float(offset["physics"]), robot=float(offset["robot"]))
    for i, j in enumerate(p.JOINTS):
        row("tracking rms (measured - commanded)", j, "deg", physics=_rms(meas["physics"][:, i] - cmd["physics"][:, i]),
            robot=_rms(meas["robot"][:, i] - cmd["robot"][:, i]),
            robot_vs_physics=_rms(aligned(meas["robot"], "robot")[:, i] - aligned(meas["physics"], "physics")[:, i]))
    for i, j in enumerate(p.JOINTS):
        row("servo lag (measured behind commanded)", j, "ms",
            **{k: lag_ticks(cmd[k][:, i], meas[k][:, i]) * TICK_S * 1e3 for k in ("physics", "robot")})
    third = n // 3
    for part, sl in (("start", slice(0, third)), ("end", slice(n - third, n))):
        for i, j in enumerate(p.JOINTS):
            row(f"commands' lag behind the plan ({part} third)", j, "ms",
                **{k: lag_ticks(cmd["plan"][sl, i], cmd[k][sl, i]) * TICK_S * 1e3 for k in ("physics", "robot")})
    for i, j in enumerate(p.JOINTS):
        row("commands - plan rms (time bases aligned)", j, "deg",
            **{k: _rms(aligned(cmd[k], k)[:, i] - cmd["plan"][:, i]) for k in ("physics", "robot")})
    t_plan, v_plan = bodies["plan"].joints["commanded"]
    period = period_s(t_plan, v_plan["left_hip"])
    for foot in FEET:
        steps = {}
        for k in ("physics", "robot"):
            t, s = bodies[k].switches
            inside = t < n * TICK_S
            steps[k] = touchdowns(t[inside], s[foot][inside] > 0, debounce_s, settle_s) / ((n * TICK_S - settle_s) / period)
        row("touch-downs per period", foot, "1", plan=1.0, **steps)
    heights = hip_heights or {}
    lows = {k: float(np.min(h)) for k, h in heights.items() if len(h)}
    row("lowest hip height", "hips", "m", **lows)
    row("fell (hips below the fall height)", "hips", "", **{k: "yes" if v < fall_hip_height_m else "no" for k, v in lows.items()})
    row("gait period (plan's left hip)", "", "s", plan=period)
    row("common run", "", "ticks", plan=n, physics=n, robot=n)
    return rows


def three_way_markdown(rows: list[dict]) -> str:
    def cell(v):
        return f"{v:.3g}" if isinstance(v, float) else str(v)

    head = ["quantity", "item", "unit", "plan", "physics", "robot", "robot_vs_physics"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(cell(r[h]) for h in head) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def write_three_way(rows: list[dict], csv_path: str | Path, md_path: str | Path) -> None:
    import csv

    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()} for r in rows)
    Path(md_path).write_text(three_way_markdown(rows))


def one_period_runs(plan, physics, robot) -> dict[str, tuple[np.ndarray, dict[str, np.ndarray]]]:
    """The series `cpg.plots.one_period.plot_one_period` overlays: the plan's commands, the physics run's and the
    robot's measured angles, each read by the standard topics (the plotting is the caller's: cpg.plots is above)."""
    return {"plan": read_standard(plan, NEEDS["plan"]).joints["commanded"],
            "physics": read_standard(physics, NEEDS["physics"]).joints["measured"],
            "robot": read_standard(robot, NEEDS["robot"]).joints["measured"]}


def hip_heights(physics: str | Path, robot: str | Path) -> dict[str, np.ndarray]:
    """The plants' record of the hip height (m): the physics run's /physics/body, the virtual RedBot's plant.csv
    beside its run.mcap (a real RedBot has neither: its falls are not measured here)."""
    from cpg.record import read_mcap

    out = {}
    body = read_mcap(physics).scalars.get("/physics/body")
    if body is not None and "hip_height_m" in body.values:
        out["physics"] = body.values["hip_height_m"]
    plant = Path(robot).parent / "plant.csv" if Path(robot).suffix == ".mcap" else Path(robot) / "plant.csv"
    if plant.exists():
        table = np.genfromtxt(plant, delimiter=",", names=True)
        out["robot"] = np.atleast_1d(table["hip_height_m"])
    return out


def knee_fault_link_effect(faulty: str | Path, correct: str | Path, *, clearance_m: float = 0.005, debounce_s: float = 0.03,
                           settle_s: float = 0.5, after_s: float = 0.1, swing_leg: str = "right", geo=None) -> dict[str, float]:
    """Figure 45 through the link: a run with a mis-scaled knee against the correct run of the same controller,
    both robot recordings on one tick axis (ticks since START), read by the standard topics.

    The definitions of `cpg.physics.validation.knee_fault_effect`, at the link's 20 ms instead of the physics'
    1 ms: a scuff is a touch-down of the swing leg's foot switch (/sensors/switches, openings shorter than
    `debounce_s` filled in) while the correct run's commands hold that foot `clearance_m` above the other
    (`cpg.physics.metrics.commanded_swing`); the other hip's bump is the rise of its measured angle (faulty -
    correct) within `after_s` after each scuff, averaged over the scuffs, against the same statistic half a
    period later (the control)."""
    from cpg.physics.metrics import commanded_swing, debounced
    from cpg.physics.simulate import Commands
    from cpg.robot import Geometry

    runs = {k: read_standard(v, NEEDS["robot"]) for k, v in (("faulty", faulty), ("correct", correct))}
    same_controller(*runs.values())
    n = int(min(_by_tick(b.joints["measured"][0]).max() for b in runs.values())) + 1
    cmd = _grid(*runs["correct"].joints["commanded"], n)
    if np.isnan(cmd).any():  # a tick the link lost: hold the command before it
        cmd = np.array([np.interp(np.arange(n), np.flatnonzero(~np.isnan(c)), c[~np.isnan(c)]) for c in cmd.T]).T
    leg = ("left", "right").index(swing_leg)
    swing = commanded_swing(Commands(cmd, TICK_S), geo or Geometry(), clearance_m)[:, leg]
    start = int(round(settle_s / TICK_S))

    def closed(body):
        t, s = body.switches
        out = np.zeros(n, bool)
        k = _by_tick(t)
        ok = (k >= 0) & (k < n)
        out[k[ok]] = s[f"{swing_leg}_foot"][ok] > 0
        return debounced(out[:, None], TICK_S, debounce_s)[:, 0]

    def dragged(body):  # share of the commanded swing (after settle_s) with the swing foot's switch closed
        in_swing = swing.copy()
        in_swing[:start] = False
        return float(np.mean(closed(body)[in_swing])) if in_swing.any() else float("nan")

    def onsets(body):
        c = closed(body)
        on = np.zeros(n, bool)
        on[1:] = c[1:] & ~c[:-1]
        on[:start] = False
        return np.flatnonzero(on & swing)

    def skims(body):  # the swing foot on the floor while commanded in swing: a late lift-off or a touch-down
        c = closed(body) & swing
        on = np.zeros(n, bool)
        on[1:] = c[1:] & ~c[:-1]
        on[:start] = False
        return np.flatnonzero(on)

    events = skims(runs["faulty"])
    other = p.JOINTS.index(f"{'left' if leg else 'right'}_hip")
    deviation = _grid(*runs["faulty"].joints["measured"], n)[:, other] - _grid(*runs["correct"].joints["measured"], n)[:, other]
    t_plan, v_plan = runs["correct"].joints["commanded"]
    half = int(round(0.5 * period_s(t_plan, v_plan["left_hip"]) / TICK_S))
    width = max(1, int(round(after_s / TICK_S)))

    def rise(at):
        at = at[at + width < n]
        vals = [np.nanmax(deviation[e:e + width + 1]) - deviation[e] for e in at if np.isfinite(deviation[e])]
        return float(np.mean(vals)) if vals else 0.0

    seconds = max((n - start) * TICK_S, 1e-9)
    return {"scuffs_per_s_faulty": len(onsets(runs["faulty"])) / seconds, "scuffs_per_s_correct": len(onsets(runs["correct"])) / seconds,
            "skims_per_s_faulty": len(events) / seconds, "skims_per_s_correct": len(skims(runs["correct"])) / seconds,
            "other_hip_bump_deg": rise(events), "other_hip_bump_control_deg": rise(events + half),
            "swing_contact_share_faulty": dragged(runs["faulty"]), "swing_contact_share_correct": dragged(runs["correct"]),
            "seconds": seconds}


def three_way_parts(csv_path: str | Path, knee_json: str | Path) -> list[tuple[list[dict], str]]:
    """The hardware report's (rows, caption) pairs of rule hardware_compare_three: the three-way table and
    Figure 45 through the link (for `cpg.reporting.html_table`)."""
    import csv
    import json

    with open(csv_path, newline="") as f:
        rows = list(csv.DictReader(f))
    k = json.loads(Path(knee_json).read_text())
    e, fault = k["effect"], k["knee_fault"]
    pairs = (("swing-foot scuffs (touch-downs in commanded swing) per s", "scuffs_per_s_faulty", "scuffs_per_s_correct"),
             ("swing foot on the floor, share of commanded swing", "swing_contact_share_faulty", "swing_contact_share_correct"),
             ("skims (foot down in commanded swing: late lift-off or touch-down) per s", "skims_per_s_faulty", "skims_per_s_correct"),
             ("other hip's rise within 0.1 s of a skim, deg (correct column: half a period later, the control)",
              "other_hip_bump_deg", "other_hip_bump_control_deg"))
    knee = [{"measure": name, "mis-scaled knee": e[a], "correct knee": e[b]} for name, a, b in pairs]
    return [(rows, "Plan, physics-only run and virtual-RedBot run of one controller (physics.validation.dspic.controller), "
                   "read by the standard topics /joints/commanded, /joints/measured and /sensors/switches"),
            (knee, f"Figure 45 through the link: the {fault['joint'].replace('_', ' ')} commanded {fault['commanded_deg']:g} deg "
                   f"reaching {fault['reached_deg']:g} (cpg.hardware.faults.MiscaledJoint) against the correct run")]
