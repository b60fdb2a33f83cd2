"""Physics benchmark: simulated seconds per wall second of the MuJoCo RedBot.

Workload: 10 s of a 1 Hz sine gait (hips +-20 deg in antiphase, each knee flexing 40 deg
while its hip swings forward) on the default model (1 ms steps, 20 ms commands). Three
measurements in the same process, so their ratios hold on a shared machine:

- ``mj_step`` alone: the same commands fed straight to the actuators, nothing recorded
  (the floor: what MuJoCo itself costs);
- `Simulator.run`: the pipeline's driver (slew-limited setpoints, per-step contact scan,
  contact forces, slip Jacobians, every array recorded);
- `Simulator.run` + `gait_metrics` + the glued-foot torque analysis (one pipeline job
  without the video and the recording).

Best and median of 5 repeats, wall and CPU time (the CPU rate is the one to compare across
runs on a shared machine). Writes reports/benchmarks/physics.json and physics.md.
"""

from __future__ import annotations

import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from cpg.physics import Commands, PhysicsSettings, Simulator  # noqa: E402
from cpg.physics.metrics import gait_metrics  # noqa: E402
from cpg.physics.simulate import _mujoco_angles  # noqa: E402
from cpg.robot import JOINTS, analyse_torques, load_geometry, load_servos  # noqa: E402

REPEATS = 5
DURATION_S = 10.0


def sine_gait(duration_s: float) -> Commands:
    t = np.arange(0, duration_s, 0.02)
    ph = 2 * np.pi * t
    return Commands(np.stack([20 * np.sin(ph), 180 - 40 * np.clip(np.cos(ph), 0, None),
                              -20 * np.sin(ph), 180 - 40 * np.clip(-np.cos(ph), 0, None)], axis=1), 0.02)


def timed(fn) -> tuple[list[float], list[float]]:
    """Wall and CPU seconds of each repeat (CPU time is what a shared, overloaded machine does not inflate)."""
    wall, cpu = [], []
    for _ in range(REPEATS):
        start, start_cpu = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    return wall, cpu


def main() -> None:
    import mujoco

    geo = load_geometry(ROOT / "data" / "thesis" / "redbot_geometry.csv")
    servos = load_servos(ROOT / "data" / "thesis" / "table01_servos.csv")
    sim = Simulator(geo, servos, PhysicsSettings())
    cmd = sine_gait(DURATION_S)
    targets = np.repeat(_mujoco_angles(cmd.angles_deg), 20, axis=0)

    def raw():
        d = sim.initial_state(cmd.angles_deg[0])
        for row in targets:
            d.ctrl[:] = row
            mujoco.mj_step(sim.model, d)

    def driver():
        sim.run(cmd)

    def job():
        traj = sim.run(cmd)
        gait_metrics(traj, cmd, geo, servos, settle_s=0.5, frequency_hz=1.0)
        analyse_torques({j: cmd.joint(j) for j in JOINTS}, cmd.tick_s, geo)

    results = {}
    for name, fn in (("mj_step only", raw), ("Simulator.run", driver), ("run + metrics + torque analysis", job)):
        times, cpu = timed(fn)
        results[name] = {"best_s": min(times), "median_s": statistics.median(times),
                         "sim_s_per_wall_s_best": DURATION_S / min(times),
                         "sim_s_per_wall_s_median": DURATION_S / statistics.median(times),
                         "cpu_best_s": min(cpu), "sim_s_per_cpu_s_best": DURATION_S / min(cpu)}
        print(name, results[name], flush=True)
    base = results["mj_step only"]["cpu_best_s"]
    meta = {"simulated_s": DURATION_S, "timestep_s": float(sim.model.opt.timestep), "repeats": REPEATS,
            "mujoco": mujoco.__version__, "python": platform.python_version(), "cpus": os.cpu_count(),
            "load_average_1min": os.getloadavg()[0]}
    out = ROOT / "reports" / "benchmarks"
    out.mkdir(parents=True, exist_ok=True)
    (out / "physics.json").write_text(json.dumps({"meta": meta, "results": results}, indent=1))
    lines = [
        "# Physics benchmark (benchmarks/bench_physics.py)",
        "",
        f"10 s of a 1 Hz sine gait on the default MuJoCo RedBot ({1000 * meta['timestep_s']:g} ms steps, 20 ms commands), "
        f"MuJoCo {meta['mujoco']}, Python {meta['python']}, {meta['cpus']} CPUs, 1-min load average "
        f"{meta['load_average_1min']:.2f} at the end (the machine is shared). Best / median of {REPEATS}.",
        "",
        "| workload | simulated s per wall s (best) | (median) | simulated s per CPU s (best) | CPU time vs mj_step only |",
        "| --- | --- | --- | --- | --- |",
    ]
    for name, r in results.items():
        lines.append(f"| {name} | {r['sim_s_per_wall_s_best']:.1f} | {r['sim_s_per_wall_s_median']:.1f} | "
                     f"{r['sim_s_per_cpu_s_best']:.1f} | {r['cpu_best_s'] / base:.2f}x |")
    lines += ["", "The driver's overhead over bare `mj_step` is the per-step Python loop: the contact scan, "
              "`mj_contactForce` and the slip Jacobian (`mj_jac`) per foot contact, and copying the state out."]
    (out / "physics.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
