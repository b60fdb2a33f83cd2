"""Physics benchmark: simulated seconds per wall second of the MuJoCo RedBot.

Workload: 10 s of a 1 Hz sine gait (hips +-20 deg in antiphase, each knee flexing 40 deg
while its hip swings forward) on the default model (the RedBot on its pole, pitch locked, 1 ms
steps, 20 ms commands). Measurements in the same process, so their ratios hold on a shared machine:

- ``mj_step`` alone: the servo law and `mj_step`, nothing recorded (the floor: what MuJoCo and
  the servo cost);
- `Simulator.run`: the pipeline's driver (PWM-held setpoints, the hobby-servo law, per-step
  contact scan, contact forces, slip Jacobians, every array recorded), pitch locked and free
  (the free run falls and stops early, so its rate is over what it simulated);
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
from cpg.physics.simulate import _mujoco_angles, servo_torques  # noqa: E402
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
    free = Simulator(geo, servos, PhysicsSettings(pitch="free"))
    cmd = sine_gait(DURATION_S)
    targets = np.repeat(_mujoco_angles(cmd.angles_deg), 20, axis=0)
    free_seconds = []

    def raw():
        d = sim.initial_state(cmd.angles_deg[0])
        qa, da = sim.joint_qpos_slice, sim.joint_dof_slice
        for row in targets:
            d.ctrl[:] = servo_torques(row - d.qpos[qa], d.qvel[da], sim.stall, sim.no_load, sim.dead_zone, sim.full_drive, sim.rate)[0]
            mujoco.mj_step(sim.model, d)

    def driver():
        sim.run(cmd)

    def driver_free():
        traj = free.run(cmd, stop_after_fall_s=1.0)
        free_seconds.append(float(traj.t_s[-1] - cmd.t0_s))

    def job():
        traj = sim.run(cmd)
        gait_metrics(traj, cmd, geo, servos, settle_s=0.5, frequency_hz=1.0)
        analyse_torques({j: cmd.joint(j) for j in JOINTS}, cmd.tick_s, geo)

    results = {}
    for name, fn in (("mj_step + servo law only", raw), ("Simulator.run (pitch locked)", driver),
                     ("Simulator.run (pitch free, stops 1 s after the fall)", driver_free),
                     ("run + metrics + torque analysis", job)):
        times, cpu = timed(fn)
        simulated = free_seconds[-1] if "free" in name else DURATION_S
        results[name] = {"simulated_s": simulated, "best_s": min(times), "median_s": statistics.median(times),
                         "sim_s_per_wall_s_best": simulated / min(times),
                         "sim_s_per_wall_s_median": simulated / statistics.median(times),
                         "cpu_best_s": min(cpu), "sim_s_per_cpu_s_best": simulated / min(cpu)}
        print(name, results[name], flush=True)
    base = results["mj_step + servo law only"]["sim_s_per_cpu_s_best"]
    meta = {"simulated_s": DURATION_S, "timestep_s": float(sim.model.opt.timestep), "repeats": REPEATS,
            "mujoco": mujoco.__version__, "python": platform.python_version(), "cpus": os.cpu_count(),
            "load_average_1min": os.getloadavg()[0]}
    out = ROOT / "reports" / "benchmarks"
    out.mkdir(parents=True, exist_ok=True)
    (out / "physics.json").write_text(json.dumps({"meta": meta, "results": results}, indent=1))
    lines = [
        "# Physics benchmark (benchmarks/bench_physics.py)",
        "",
        f"10 s of a 1 Hz sine gait on the default MuJoCo RedBot on its pole ({1000 * meta['timestep_s']:g} ms steps, 20 ms commands), "
        f"MuJoCo {meta['mujoco']}, Python {meta['python']}, {meta['cpus']} CPUs, 1-min load average "
        f"{meta['load_average_1min']:.2f} at the end (the machine is shared). Best / median of {REPEATS}.",
        "",
        "| workload | simulated s | simulated s per wall s (best) | (median) | simulated s per CPU s (best) | CPU per simulated s vs mj_step + servo |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for name, r in results.items():
        lines.append(f"| {name} | {r['simulated_s']:.2f} | {r['sim_s_per_wall_s_best']:.1f} | {r['sim_s_per_wall_s_median']:.1f} | "
                     f"{r['sim_s_per_cpu_s_best']:.1f} | {base / r['sim_s_per_cpu_s_best']:.2f}x |")
    lines += ["", "The driver's overhead over bare `mj_step` and the servo law is the per-step Python loop: the contact "
              "scan, `mj_contactForce` per contact and the slip Jacobian (`mj_jac`) per foot in contact, and copying "
              "the state out. The pipeline's goal: >= 15 simulated s per CPU s for `Simulator.run`."]
    (out / "physics.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
