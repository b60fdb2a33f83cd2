"""Hardware-link benchmark: 60 s at 50 Hz on both virtual robots, a fault run, calibration.

For each virtual robot (host build on a pty; Cortex-M3 under QEMU with -icount
shift=5,align=on,sleep=on) the combined human controller (tests/data/firmware, or
results/human/combined.yaml when the pipeline made one) runs on its on-chip CPG for 60 s.
Measured: samples received and expected (from the robot's tick counter), gaps the host
flagged against an oracle of what the robot really sent (`FaultyPort` with no faults decodes
the raw stream itself): undetected gaps must be 0; the sample rate by the host's clock
(target: within 1 % of 50 Hz); the firmware's tick lateness; whether the measured ADC equals the
Python servo model of the commanded pulses. Then a 20 s table run on the host robot with
injected byte faults (drops, bit flips, garbage) counts faults injected, frames detected bad,
samples lost and samples lost but not flagged; and a calibration of an injected error.

Physics plant (issue 23): the closed-loop controller (tests/data/firmware/human_closed_loop_controller.yaml,
its sensor inputs read on the chip) for DURATION_S on the MuJoCo RedBot behind the link, host build and
QEMU: the plant's real-time factor (simulated time over time spent stepping), the share of the run's 50 Hz
samples that arrived (target >= 99.9 % without injected faults) and the plant's tick lateness.
`CPG_BENCH_HW_PARTS=physics` runs only that part and keeps the rest of hardware.json.

Writes reports/benchmarks/hardware.json and hardware.md. The machine may be shared: the load
average is recorded with each run.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cpg.hardware import protocol as p  # noqa: E402
from cpg.hardware.calibrate import SweepSettings, calibrate  # noqa: E402
from cpg.hardware.faults import FaultyPort  # noqa: E402
from cpg.hardware.journal import read_journal  # noqa: E402
from cpg.hardware.link import Link, open_port  # noqa: E402
from cpg.hardware.plan import load_plan, load_table  # noqa: E402
from cpg.hardware.servo_model import simulate_adc  # noqa: E402
from cpg.hardware.session import run_session  # noqa: E402
from cpg.hardware.virtual import ServoSettings, VirtualRobot  # noqa: E402

DURATION_S = float(os.environ.get("CPG_BENCH_HW_S", 60))
FAULT_S = 20.0
OUT = ROOT / "reports" / "benchmarks"
CLOSED_LOOP = ROOT / "tests" / "data" / "firmware" / "human_closed_loop_controller.yaml"
PARTS = os.environ.get("CPG_BENCH_HW_PARTS", "link,physics").split(",")
CONTROLLER = ROOT / "results" / "human" / "combined.yaml"
if not CONTROLLER.exists():
    CONTROLLER = ROOT / "tests" / "data" / "firmware" / "human_combined_controller.yaml"


def run_stats(out: Path, faulty: FaultyPort, outcome) -> dict:
    data = read_journal(out)
    s = data.samples
    start = int(next(e for e in data.events if e["kind"] == "start")["tick"])
    run = s["state"] != p.STATE_IDLE
    received = set(s["tick"].tolist())  # the whole journal: the run and the stopped robot's last samples
    span = set(range(start + 1, int(s["tick"].max()) + 1))
    ticks = s["tick"][run]
    flagged = sum(int(g["count"]) for g in data.gaps())
    sent = {t for t in faulty.counts.sent_sample_ticks if t in span}
    host_t = s["host_time_s"][run]
    rate = (int(ticks.max()) - int(ticks.min())) / (host_t[-1] - host_t[0])
    return {"samples": len(received), "expected": len(span), "lost": len(span - received), "flagged_lost": flagged,
            "undetected_gaps": len(span - received) - flagged, "received_but_never_sent": len(received - sent),
            "rate_hz": rate, "rate_error_pct": 100 * (rate - 50.0) / 50.0,
            "firmware_late_us_mean": float(s["late_us"][run].mean()), "firmware_late_us_max": int(s["late_us"][run].max()),
            "overruns": int(s["overruns"][run].max() - s["overruns"][run].min()), "ended": outcome.ended,
            "robot_stopped": outcome.robot_stopped, "load_average": os.getloadavg()[0]}


def servo_agreement(out: Path) -> dict:
    s = read_journal(out).samples
    run = s["state"] != p.STATE_IDLE
    adc = np.stack([s[f"adc_{j}"][run] for j in p.JOINTS], axis=1)
    pulses = np.stack([s[f"pulse_us_{j}"][run] for j in p.JOINTS], axis=1)
    contiguous = bool(np.all(np.diff(s["tick"][run]) == 1))
    model = simulate_adc(pulses, ServoSettings().constants())
    diff = np.abs(adc - model)
    return {"contiguous": contiguous, "adc_equal_fraction": float(np.mean(diff == 0)), "adc_max_diff_counts": int(diff.max()),
            "adc_rms_diff_deg": float(np.sqrt(np.mean((diff * p.ADC_SPAN_DEG / p.ADC_MAX) ** 2)))}


def physics_runs(tmp: Path) -> dict:
    """The closed-loop controller on the physics plant, host build and QEMU: real-time factor and sample share."""
    from cpg.hardware.plan import load_controller_plan
    from cpg.hardware.virtual import make_physics_plant

    out = {"duration_s": DURATION_S, "controller": str(CLOSED_LOOP.relative_to(ROOT)), "robots": {}}
    plan = load_controller_plan(CLOSED_LOOP, DURATION_S)
    for target in ("host", "m3"):
        print(f"{target}: {DURATION_S:g} s of the closed loop on the physics plant", flush=True)
        with VirtualRobot(target, controller=CLOSED_LOOP, plant="physics", physics_plant=make_physics_plant()) as robot:
            with Link(open_port(robot.port)) as link:
                outcome = run_session(link, plan, DURATION_S, tmp / f"physics_{target}", record=False)
            loop = robot.plant_loop
            loop.close()
        s = read_journal(tmp / f"physics_{target}").samples
        run_ticks = s["run_tick"][s["state"] == p.STATE_CPG]
        expected = int(round(DURATION_S / 0.02))
        r = {"samples": int(len(run_ticks)), "expected": expected, "share_pct": 100.0 * len(set(run_ticks.tolist())) / expected,
             "lost": int(outcome.lost), "realtime_factor": loop.realtime_factor, "plant_late_ms_max": 1000 * max(loop.log["late_s"]),
             "ended": outcome.ended, "load_average": os.getloadavg()[0]}
        out["robots"][target] = r
        print(json.dumps(r), flush=True)
    return out


def main() -> int:
    if PARTS == ["physics"]:
        results = json.loads((OUT / "hardware.json").read_text()) if (OUT / "hardware.json").exists() else {}
        with tempfile.TemporaryDirectory() as tmp:
            results["physics"] = physics_runs(Path(tmp))
        OUT.mkdir(parents=True, exist_ok=True)
        (OUT / "hardware.json").write_text(json.dumps(results, indent=1))
        (OUT / "hardware.md").write_text(report(results))
        return 0
    results = {"duration_s": DURATION_S, "controller": str(CONTROLLER.relative_to(ROOT)), "robots": {}}
    plan = load_plan(CONTROLLER, "cpg", DURATION_S)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for target in ("host", "m3"):
            print(f"{target}: {DURATION_S:g} s of CPG mode", flush=True)
            with VirtualRobot(target, controller=CONTROLLER) as robot:
                with Link(faulty := FaultyPort(open_port(robot.port))) as link:
                    outcome = run_session(link, plan, DURATION_S, tmp / target, record=False)
            r = run_stats(tmp / target, faulty, outcome)
            r["servo_model"] = servo_agreement(tmp / target)
            results["robots"][target] = r
            print(json.dumps(r), flush=True)
        tick = np.arange(33)
        phase = 2 * np.pi * tick / 33
        table = tmp / "table.csv"
        pd.DataFrame({"tick": tick, "left_hip_deg": 20 * np.sin(phase), "left_knee_deg": 150 + 25 * np.cos(phase),
                      "right_hip_deg": -20 * np.sin(phase), "right_knee_deg": 150 - 25 * np.cos(phase)}).to_csv(table, index=False)
        print(f"faults: {FAULT_S:g} s of table mode with byte faults", flush=True)
        with VirtualRobot("host") as robot:
            with Link(faulty := FaultyPort(open_port(robot.port), seed=5, drop=0.002, flip=0.002, garbage=0.03)) as link:
                outcome = run_session(link, load_table(table), FAULT_S, tmp / "faults", record=False)
                stats = link.stats
        f = run_stats(tmp / "faults", faulty, outcome)
        c = faulty.counts
        f.update({"dropped_bytes": c.dropped_bytes, "flipped_bits": c.flipped_bits, "garbage_bursts": c.garbage_bursts,
                  "damaged_frames_to_host": c.damaged_frames_to_host, "damaged_frames_to_robot": c.damaged_frames_to_robot,
                  "host_bad_frames": stats.bad_frames, "host_seq_lost_frames": stats.lost_frames, "command_retries": stats.retries})
        results["faults"] = f
        print(json.dumps(f), flush=True)
        injected = {"left_knee": (1.0, 20.0), "right_hip": (1.05, -3.0)}
        settings = ServoSettings(calibration_gain={j: g for j, (g, _) in injected.items()},
                                 calibration_offset_deg={j: o for j, (_, o) in injected.items()})
        with VirtualRobot("host", settings) as robot:
            cal = calibrate(lambda: Link(open_port(robot.port)), tmp / "cal", SweepSettings())
        results["calibration"] = {"injected": injected, **cal}
        if "physics" in PARTS:
            results["physics"] = physics_runs(tmp)
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "hardware.json").write_text(json.dumps(results, indent=1))
    (OUT / "hardware.md").write_text(report(results))
    print(report(results))
    return 0


def report(r: dict) -> str:
    lines = ["# Hardware link benchmark", ""]
    if "robots" not in r:  # only the physics part has run
        return "\n".join(lines + physics_report(r.get("physics"))) + "\n"
    lines += [
             f"`benchmarks/bench_hardware.py`: {r['duration_s']:g} s of the combined controller ({r['controller']}) on "
             "its on-chip CPG at 50 Hz on both virtual robots; a fault run; a calibration. Undetected gaps are ticks "
             "without a sample that the host did not flag, counted against an oracle that decodes the raw stream.", "",
             "| robot | samples | expected | lost | undetected gaps | rate (Hz) | rate error | firmware tick lateness mean / max (us) "
             "| overruns | ADC = servo model | load average |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    names = {"host": "host build (pty)", "m3": "Cortex-M3 under QEMU"}
    for target, x in r["robots"].items():
        sm = x["servo_model"]
        lines.append(f"| {names[target]} | {x['samples']} | {x['expected']} | {x['lost']} | {x['undetected_gaps']} | "
                     f"{x['rate_hz']:.3f} | {x['rate_error_pct']:+.2f} % | {x['firmware_late_us_mean']:.0f} / "
                     f"{x['firmware_late_us_max']} | {x['overruns']} | {100 * sm['adc_equal_fraction']:.1f} % equal, max "
                     f"{sm['adc_max_diff_counts']} counts, RMS {sm['adc_rms_diff_deg']:.2f} deg | {x['load_average']:.1f} |")
    lines += ["", "ADC = servo model: the measured ADC against `cpg.hardware.servo_model` fed the recorded pulses with "
              "exact 20 ms ticks. Under QEMU every tick is exactly 20 ms of emulated time, so they must agree count for "
              "count; the host build advances its servos by the real time between ticks (and a skipped tick shifts the "
              "model by one tick from then on), so it agrees only closely."]
    f = r["faults"]
    lines += ["", "## Faults (host build, table mode, "
              f"{FAULT_S:g} s)", "", "| injected | count |", "|---|---|",
              f"| dropped bytes | {f['dropped_bytes']} |", f"| flipped bits | {f['flipped_bits']} |",
              f"| garbage bursts between frames | {f['garbage_bursts']} |",
              f"| frames to the host damaged | {f['damaged_frames_to_host']} |",
              f"| frames to the robot damaged (commands resent: {f['command_retries']}) | {f['damaged_frames_to_robot']} |",
              "", "| detected | count |", "|---|---|",
              f"| frames the host found bad (COBS/CRC) | {f['host_bad_frames']} |",
              f"| frames missing by sequence number | {f['host_seq_lost_frames']} |",
              f"| samples lost / flagged as gaps / undetected | {f['lost']} / {f['flagged_lost']} / {f['undetected_gaps']} |",
              f"| run ended | {f['ended']}, robot stopped: {f['robot_stopped']} |"]
    c = r["calibration"]
    lines += ["", "## Calibration (host build)", "", "| joint | injected gain, offset | fitted gain | fitted offset (deg) | "
              "max error before (deg) | after (deg) |", "|---|---|---|---|---|---|"]
    for j, fit in c["joints"].items():
        g, o = c["injected"].get(j, (1.0, 0.0))
        lines.append(f"| {j} | {g:g}, {o:+g} | {fit['gain']:.4f} | {fit['offset_deg']:+.2f} | "
                     f"{c['error_before_deg'][j]:.2f} | {c['error_after_deg'][j]:.2f} |")
    return "\n".join(lines + physics_report(r.get("physics"))) + "\n"


def physics_report(ph: dict | None) -> list[str]:
    if not ph:
        return []
    lines = ["", f"## Physics plant (`--plant physics`), closed loop on the chip, {ph['duration_s']:g} s", "",
             f"{ph['controller']}: the firmware reads the plant's switches and ADC counts each tick and feeds them to "
             "cpg_inputs(); the plant is the clock, paced at one tick per 20 ms of wall time.", "",
             "| robot | samples / expected | share | lost | plant real-time factor | plant lateness max (ms) | ended | load average |",
             "|---|---|---|---|---|---|---|---|"]
    names = {"host": "host build (pty)", "m3": "Cortex-M3 under QEMU"}
    for target, x in ph["robots"].items():
        lines.append(f"| {names[target]} | {x['samples']} / {x['expected']} | {x['share_pct']:.2f} % | {x['lost']} | "
                     f"{x['realtime_factor']:.1f} | {x['plant_late_ms_max']:.0f} | {x['ended']} | {x['load_average']:.1f} |")
    return lines


if __name__ == "__main__":
    if sys.argv[1:] == ["--report-only"]:  # rewrite hardware.md from hardware.json
        (OUT / "hardware.md").write_text(report(json.loads((OUT / "hardware.json").read_text())))
        sys.exit(0)
    sys.exit(main())
