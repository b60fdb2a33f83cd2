"""Physics benchmark: simulated seconds per CPU and per wall second of the MuJoCo RedBot.

Workload: 10 s of a 1 Hz sine gait (hips +-20 deg in antiphase, each knee flexing 40 deg
while its hip swings forward) on the default model (the RedBot on its pole, pitch locked, 1 ms
steps, 20 ms commands). Measurements in the same process, so their ratios hold on a shared machine:

- bare ``mj_step``: the driver's own servo torques replayed (the same trajectory, so the same
  contacts), nothing else; in a Python loop (one call per step) and natively (one
  `mujoco.rollout` of the whole torque sequence: the floor of MuJoCo itself);
- ``mj_step`` + servo law: the servo law in numpy and `mj_step`, nothing recorded;
- `Simulator.run`: the pipeline's driver (PWM-held setpoints, the hobby-servo law, per-step
  contact scan, contact forces, slip Jacobians, every array recorded), pitch locked and free
  (the free run falls and stops early, so its rate is over what it simulated);
- `Simulator.run` + `gait_metrics` + the glued-foot torque analysis (one pipeline job
  without the video and the recording);
- closed loop with sensor inputs: the human controller with 5 zero-gain inputs (its trajectory
  is the open loop's, so bare ``mj_step`` of the human run is its floor) in the batch (each
  member's sensors read, its input term, all networks in one compiled call) and in `run_closed_loop`;
- `BatchEvaluator` (cpg.physics.batch, the GA's evaluator): a population of `MEMBERS` members
  (the gait at amplitudes 0.8-1.2x), the servo law in native code, at 1 and 2 threads; its
  rates are per member (member-seconds simulated per CPU or wall second), and its "thread
  speed-up" is the 2-thread wall rate over the 1-thread one (CPU s / wall s says how many
  cores the run actually got on the shared machine).

- the physics GA (cpg.physics.search, issue 24 item 1): the same search (the sine gait's readout
  genes, population `GA_POPULATION`, `GA_GENERATIONS` generations of 6 s runs) with
  ``evaluator="driver"`` (member by member through `Simulator.run`, before) and ``"batch"`` (one
  `BatchEvaluator` batch per generation, after), in the same run; GA evaluations per CPU second
  and per wall second, and a check that both searches evaluated the same numbers.
  ``--ga`` runs only this part and updates its entries in physics.json and its section in physics.md.

Best and median of 5 repeats, wall and CPU time (the CPU rate is the one to compare across
runs on a shared machine). Writes reports/benchmarks/physics.json and physics.md.
"""

from __future__ import annotations

import json
import os
import platform
import statistics
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from cpg.physics import Commands, PhysicsSettings, Simulator  # noqa: E402
from cpg.physics import batch as batch_module  # noqa: E402
from cpg.model.controller import controller_from_dict, load_controller  # noqa: E402
from cpg.physics.batch import BatchEvaluator, ControllerPopulation  # noqa: E402
from cpg.physics.closed_loop import run_closed_loop  # noqa: E402
from cpg.physics.gaits import controller_commands  # noqa: E402
from cpg.physics.metrics import gait_metrics  # noqa: E402
from cpg.physics.simulate import _mujoco_angles, servo_torques  # noqa: E402
from cpg.robot import JOINTS, analyse_torques, load_geometry, load_servos  # noqa: E402

REPEATS = 5
DURATION_S = 10.0
MEMBERS = 16
BARE_PYTHON = "bare mj_step, Python loop (the driver's torques replayed)"
BARE_NATIVE = "bare mj_step, native (rollout of the driver's torques)"
SCALING_1 = "2 bare native runs, one thread"
HUMAN = ROOT / "tests" / "data" / "firmware" / "human_combined_controller.yaml"
HUMAN_SERIAL = f"BatchEvaluator, {MEMBERS} human controllers, mj_step stubbed out (the share besides the physics)"
INPUTS_SERIAL = f"BatchEvaluator, {MEMBERS} human controllers with 5 sensor inputs, mj_step stubbed out (the share besides the physics)"
HUMAN_BARE = "bare mj_step, native (the human controller's run: the driver's torques)"
HUMAN_BATCH = f"BatchEvaluator, {MEMBERS} human controllers ticked per tick (closed-loop path), {{n}}"
HUMAN_INPUTS = (f"BatchEvaluator, {MEMBERS} human controllers with 5 sensor inputs (zero gains: the open loop's trajectory), "
                "sensors read, networks in one compiled call, {n}")
HUMAN_CLOSED = "run_closed_loop, the human controller with 5 sensor inputs (the driver with its sensors read)"
#: every kind of input, all doing nothing (tests/test_physics_closed_loop.py ZERO): the run is the open loop's
ZERO_INPUTS = [{"name": "left_foot", "gain": {"CPG1": 0.0}, "pulse": {"edge": "rising", "ticks": 3, "amplitude": {"CPG1": 0.0}}},
               {"name": "right_foot", "pulse": {"edge": "falling", "ticks": 2, "amplitude": {"CPG2": 0.0}}},
               {"name": "left_hip_angle", "gain": {"CPG2": 0.0}}, {"name": "right_knee_angle", "gain": {"CPG1": 0.0}},
               {"name": "drive", "gain": {"CPG1": 0.0, "CPG2": 0.0}}]
PYTHON_SHARE = f"BatchEvaluator, {MEMBERS} members, mj_step stubbed out (its Python, held under the GIL)"
SCALING_2 = "2 bare native runs, 2 threads"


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


GA_POPULATION = 12
GA_GENERATIONS = 3
GA_HEADING = "## The physics GA: member by member vs one batch per generation"


def ga_benchmark(sim: Simulator, geo, servos) -> dict:
    """The same physics GA search with the driver and with the batch (cpg.physics.search), timed in one process."""
    from cpg.physics.search import search_readout

    cfg = {"settle_s": 0.5, "fall_hip_height_m": 0.1, "fall_pitch_deg": 57.0, "verdict": {"speed_fraction": [0.5, 1.2]},
           "search": {"duration_s": 6.0, "max_slip_per_m": 0.3, "max_saturation_pct": 5.0, "penalty_m_s": 1.0,
                      "max_generations": GA_GENERATIONS, "bounds": {"hip_amplitude": [0.5, 1.3], "knee_flexion": [0.3, 1.2],
                                                                    "knee_lag": [0.75, 1.25]},
                      "ga": {"population": GA_POPULATION, "init_spread": 1.5, "truncation": 0.3, "sigma_initial": 0.1,
                             "sigma_min": 0.01, "sigma_max": 0.5}}}
    base = sine_gait(6.0)
    with BatchEvaluator(sim) as ev:
        ev.evaluate(base.angles_deg[None, :5])  # compile the native servo law outside the timing
    out, evaluated = {}, {}
    for evaluator in ("driver", "batch"):
        start, start_cpu = time.perf_counter(), time.process_time()
        result = search_readout(sim, base, 1.0, geo, servos, cfg, 12, evaluator=evaluator, designs=False)
        wall, cpu = time.perf_counter() - start, time.process_time() - start_cpu
        evaluated[evaluator] = result["evaluated"]
        out[evaluator] = {"evaluations": result["evaluations"], "wall_s": wall, "cpu_s": cpu,
                          "evaluations_per_cpu_s": result["evaluations"] / cpu, "evaluations_per_wall_s": result["evaluations"] / wall,
                          "simulated_s_per_cpu_s": result["evaluations"] * cfg["search"]["duration_s"] / cpu}
        print(f"physics GA, {evaluator}", out[evaluator], flush=True)
    out["same_evaluations"] = evaluated["driver"] == evaluated["batch"]
    out["batch_vs_driver_evaluations_per_cpu_s"] = out["batch"]["evaluations_per_cpu_s"] / out["driver"]["evaluations_per_cpu_s"]
    return out


def ga_lines(ga: dict) -> list[str]:
    d, b = ga["driver"], ga["batch"]
    return ["", GA_HEADING, "",
            f"The same search (the 1 Hz sine gait's readout genes, population {GA_POPULATION}, {GA_GENERATIONS} generations, 6 s runs, "
            "pitch locked) evaluated member by member through `Simulator.run` (before) and as one `BatchEvaluator` batch "
            "per generation (after, the pipeline's `physics_search`), in the same process:", "",
            "| evaluator | GA evaluations | CPU s | GA evaluations per CPU s | per wall s | simulated s per CPU s |",
            "| --- | --- | --- | --- | --- | --- |",
            *[f"| {name} | {r['evaluations']} | {r['cpu_s']:.2f} | {r['evaluations_per_cpu_s']:.2f} | {r['evaluations_per_wall_s']:.2f} | "
              f"{r['simulated_s_per_cpu_s']:.1f} |" for name, r in (("Simulator.run per member", d), ("BatchEvaluator per generation", b))],
            "", f"Gain: {ga['batch_vs_driver_evaluations_per_cpu_s']:.2f}x GA evaluations per CPU s; both searches evaluated "
            f"{'the same' if ga['same_evaluations'] else 'DIFFERENT'} numbers for every member (tests/test_physics_search.py)."]


def ga_only() -> None:
    geo = load_geometry(ROOT / "data" / "thesis" / "redbot_geometry.csv")
    servos = load_servos(ROOT / "data" / "thesis" / "table01_servos.csv")
    ga = ga_benchmark(Simulator(geo, servos, PhysicsSettings()), geo, servos)
    out = ROOT / "reports" / "benchmarks"
    out.mkdir(parents=True, exist_ok=True)
    js = out / "physics.json"
    data = json.loads(js.read_text()) if js.is_file() else {}
    data["ga"] = ga
    js.write_text(json.dumps(data, indent=1))
    md = out / "physics.md"
    text = md.read_text() if md.is_file() else "# Physics benchmark (benchmarks/bench_physics.py)\n"
    text = text.split("\n" + GA_HEADING)[0].rstrip("\n") + "\n"
    md.write_text(text + "\n".join(ga_lines(ga)) + "\n")


def main() -> None:
    import mujoco
    from mujoco import rollout

    geo = load_geometry(ROOT / "data" / "thesis" / "redbot_geometry.csv")
    servos = load_servos(ROOT / "data" / "thesis" / "table01_servos.csv")
    sim = Simulator(geo, servos, PhysicsSettings())
    free = Simulator(geo, servos, PhysicsSettings(pitch="free"))
    cmd = sine_gait(DURATION_S)
    targets = np.repeat(_mujoco_angles(cmd.angles_deg), 20, axis=0)
    free_seconds = []

    torques = sim.run(cmd).torque_nm
    population = np.stack([cmd.angles_deg * (0.8 + 0.4 * i / (MEMBERS - 1)) for i in range(MEMBERS)])
    batches = {n: BatchEvaluator(sim, nthread=n) for n in (1, 2)}
    batches[1].evaluate(population[:1, :5])  # compile the native servo law outside the timing

    def bare_python():
        d = sim.initial_state(cmd.angles_deg[0])
        for row in torques:
            d.ctrl[:] = row
            mujoco.mj_step(sim.model, d)

    def bare_native():
        d = sim.initial_state(cmd.angles_deg[0])
        state = np.empty(mujoco.mj_stateSize(sim.model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
        mujoco.mj_getState(sim.model, d, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        rollout.rollout(sim.model, d, state, torques[None])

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

    def batch(n):
        return lambda: batches[n].evaluate(population)

    human = load_controller(HUMAN)
    human_cmd = controller_commands(HUMAN, DURATION_S)
    human_traj = sim.run(human_cmd)
    human_torques, human_final = human_traj.torque_nm, human_traj.qpos[-1].tolist()
    human_ticks = len(human_cmd.angles_deg)
    fresh = {n: [ControllerPopulation([human] * MEMBERS) for _ in range(REPEATS * (2 if n == 1 else 1))] for n in (1, 2)}  # built outside the timing

    data = human.to_dict()
    data.update(format_version=2, inputs={"sensors": ZERO_INPUTS})
    human_inputs = controller_from_dict(data, "bench.yaml")
    with_inputs = {n: [ControllerPopulation([human_inputs] * MEMBERS, drive=1.0) for _ in range(REPEATS * (2 if n == 1 else 1))]
                   for n in (1, 2)}

    real_step = batch_module._mj_step

    def inputs_loop(n):
        def fn():
            members = with_inputs[n].pop()
            res = batches[n].evaluate(controller=members, initial_deg=members.initial_deg, ticks=human_ticks)
            assert batch_module._mj_step is not real_step or res.final_qpos[0].tolist() == human_final  # zero inputs: the open loop's run
        return fn

    def closed_single():
        run_closed_loop(sim, human_inputs, duration_s=DURATION_S, drive=1.0)

    def bare_native_human():
        d = sim.initial_state(human_cmd.angles_deg[0])
        state = np.empty(mujoco.mj_stateSize(sim.model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
        mujoco.mj_getState(sim.model, d, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        rollout.rollout(sim.model, d, state, human_torques[None])

    def closed_loop(n):
        def fn():
            members = fresh[n].pop()
            batches[n].evaluate(controller=members, initial_deg=members.initial_deg, ticks=human_ticks)
        return fn

    def stubbed(fn):  # mj_step stubbed out and the fall check with it (unstepped, a member's hip reads 0 m: it would fall at tick 0)
        real, check = batch_module._mj_step, batch_module._Run.check_last_step
        batch_module._mj_step = lambda: (lambda m, d, n: None)
        batch_module._Run.check_last_step = lambda self, members: None
        try:
            fn()
        finally:
            batch_module._mj_step, batch_module._Run.check_last_step = real, check

    def batch_python_share():  # the batch with mj_step stubbed out: the Python it runs under the GIL (serial across threads)
        stubbed(lambda: batches[1].evaluate(population))

    def closed_loop_serial_share():  # the closed loop with mj_step stubbed out: its Python and controller ticks (every tick)
        stubbed(closed_loop(1))

    def bare_native_sequential():  # the scaling baseline: two bare native runs one after the other ...
        bare_native()
        bare_native()

    def bare_native_threads():  # ... and on two threads at once (what two threads of pure C stepping get on this machine now)
        threads = [threading.Thread(target=bare_native) for _ in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()

    results = {}
    for name, fn, members in ((BARE_PYTHON, bare_python, 1), (BARE_NATIVE, bare_native, 1),
                              ("mj_step + servo law only", raw, 1), ("Simulator.run (pitch locked)", driver, 1),
                              ("Simulator.run (pitch free, stops 1 s after the fall)", driver_free, 1),
                              ("run + metrics + torque analysis", job, 1),
                              (f"BatchEvaluator, {MEMBERS} members, 1 thread", batch(1), MEMBERS),
                              (f"BatchEvaluator, {MEMBERS} members, 2 threads", batch(2), MEMBERS),
                              (PYTHON_SHARE, batch_python_share, MEMBERS),
                              (HUMAN_BARE, bare_native_human, 1),
                              (HUMAN_BATCH.format(n="1 thread"), closed_loop(1), MEMBERS),
                              (HUMAN_BATCH.format(n="2 threads"), closed_loop(2), MEMBERS),
                              (HUMAN_SERIAL, closed_loop_serial_share, MEMBERS),
                              (INPUTS_SERIAL, lambda: stubbed(inputs_loop(1)), MEMBERS),
                              (HUMAN_INPUTS.format(n="1 thread"), inputs_loop(1), MEMBERS),
                              (HUMAN_INPUTS.format(n="2 threads"), inputs_loop(2), MEMBERS),
                              (HUMAN_CLOSED, closed_single, 1),
                              (SCALING_1, bare_native_sequential, 2), (SCALING_2, bare_native_threads, 2)):
        times, cpu = timed(fn)
        simulated = (free_seconds[-1] if "free" in name else DURATION_S) * members
        results[name] = {"simulated_s": simulated, "members": members, "best_s": min(times), "median_s": statistics.median(times),
                         "sim_s_per_wall_s_best": simulated / min(times),
                         "sim_s_per_wall_s_median": simulated / statistics.median(times),
                         "cpu_best_s": min(cpu), "sim_s_per_cpu_s_best": simulated / min(cpu),
                         "cores_used": statistics.median(c / w for c, w in zip(cpu, times))}
        print(name, results[name], flush=True)
    for b in batches.values():
        b.close()
    one, two = (results[f"BatchEvaluator, {MEMBERS} members, {n} thread{'s' if n > 1 else ''}"] for n in (1, 2))
    ratios = {
        "batch_member_cpu_vs_bare_native": results[BARE_NATIVE]["sim_s_per_cpu_s_best"] / one["sim_s_per_cpu_s_best"],
        "batch_member_cpu_vs_bare_python": results[BARE_PYTHON]["sim_s_per_cpu_s_best"] / one["sim_s_per_cpu_s_best"],
        "driver_cpu_vs_bare_native": results[BARE_NATIVE]["sim_s_per_cpu_s_best"] / results["Simulator.run (pitch locked)"]["sim_s_per_cpu_s_best"],
        "batch_2_threads_wall_speedup": two["sim_s_per_wall_s_best"] / one["sim_s_per_wall_s_best"],
        "batch_2_threads_cores_used": two["cores_used"],
        "bare_native_2_threads_wall_speedup": results[SCALING_2]["sim_s_per_wall_s_best"] / results[SCALING_1]["sim_s_per_wall_s_best"],
        "batch_1_thread_vs_driver_cpu": one["sim_s_per_cpu_s_best"] / results["Simulator.run (pitch locked)"]["sim_s_per_cpu_s_best"],
    }
    cl1, cl2 = (results[HUMAN_BATCH.format(n=n)] for n in ("1 thread", "2 threads"))
    ratios["closed_loop_member_cpu_vs_bare_native"] = results[HUMAN_BARE]["sim_s_per_cpu_s_best"] / cl1["sim_s_per_cpu_s_best"]
    ratios["closed_loop_2_threads_wall_speedup"] = cl2["sim_s_per_wall_s_best"] / cl1["sim_s_per_wall_s_best"]
    ratios["closed_loop_serial_fraction"] = cl1["sim_s_per_cpu_s_best"] / results[HUMAN_SERIAL]["sim_s_per_cpu_s_best"]
    ratios["closed_loop_2_threads_amdahl_bound"] = 1.0 / (ratios["closed_loop_serial_fraction"]
                                                          + (1.0 - ratios["closed_loop_serial_fraction"]) / 2.0)
    in1, in2 = (results[HUMAN_INPUTS.format(n=n)] for n in ("1 thread", "2 threads"))
    ratios["inputs_member_cpu_vs_bare_native"] = results[HUMAN_BARE]["sim_s_per_cpu_s_best"] / in1["sim_s_per_cpu_s_best"]
    ratios["inputs_member_cpu_vs_compiled_closed_loop"] = cl1["sim_s_per_cpu_s_best"] / in1["sim_s_per_cpu_s_best"]
    ratios["inputs_2_threads_wall_speedup"] = in2["sim_s_per_wall_s_best"] / in1["sim_s_per_wall_s_best"]
    ratios["inputs_serial_fraction"] = in1["sim_s_per_cpu_s_best"] / results[INPUTS_SERIAL]["sim_s_per_cpu_s_best"]
    ratios["inputs_2_threads_amdahl_bound"] = 1.0 / (ratios["inputs_serial_fraction"] + (1.0 - ratios["inputs_serial_fraction"]) / 2.0)
    ratios["run_closed_loop_cpu_vs_bare_native"] = results[HUMAN_BARE]["sim_s_per_cpu_s_best"] / results[HUMAN_CLOSED]["sim_s_per_cpu_s_best"]
    serial = one["sim_s_per_cpu_s_best"] / results[PYTHON_SHARE]["sim_s_per_cpu_s_best"]  # CPU share of the GIL-held Python
    ratios["batch_serial_fraction"] = serial
    ratios["batch_2_threads_amdahl_bound"] = 1.0 / (serial + (1.0 - serial) / 2.0)
    ratios["batch_thread_scaling_vs_bare_native"] = ratios["batch_2_threads_wall_speedup"] / ratios["bare_native_2_threads_wall_speedup"]
    print(ratios, flush=True)
    ga = ga_benchmark(sim, geo, servos)
    base = results[BARE_NATIVE]["sim_s_per_cpu_s_best"]
    meta = {"simulated_s": DURATION_S, "timestep_s": float(sim.model.opt.timestep), "repeats": REPEATS,
            "mujoco": mujoco.__version__, "python": platform.python_version(), "cpus": os.cpu_count(),
            "load_average_1min": os.getloadavg()[0], "members": MEMBERS}
    out = ROOT / "reports" / "benchmarks"
    out.mkdir(parents=True, exist_ok=True)
    (out / "physics.json").write_text(json.dumps({"meta": meta, "results": results, "ratios": ratios, "ga": ga}, indent=1))
    lines = [
        "# Physics benchmark (benchmarks/bench_physics.py)",
        "",
        f"10 s of a 1 Hz sine gait on the default MuJoCo RedBot on its pole ({1000 * meta['timestep_s']:g} ms steps, 20 ms commands), "
        f"MuJoCo {meta['mujoco']}, Python {meta['python']}, {meta['cpus']} CPUs, 1-min load average "
        f"{meta['load_average_1min']:.2f} at the end (the machine is shared). Best / median of {REPEATS}.",
        "",
        "| workload | simulated s | simulated s per wall s (best) | (median) | simulated s per CPU s (best) "
        "| CPU per simulated s vs bare mj_step (native) | cores used (CPU / wall) |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, r in results.items():
        lines.append(f"| {name} | {r['simulated_s']:.2f} | {r['sim_s_per_wall_s_best']:.1f} | {r['sim_s_per_wall_s_median']:.1f} | "
                     f"{r['sim_s_per_cpu_s_best']:.1f} | {base / r['sim_s_per_cpu_s_best']:.2f}x | {r['cores_used']:.2f} |")
    lines += ["", f"Batched evaluator: a member costs {ratios['batch_member_cpu_vs_bare_native']:.2f}x the CPU of bare native "
              f"`mj_step` of the same trajectory ({ratios['batch_member_cpu_vs_bare_python']:.2f}x a Python loop of bare `mj_step`; "
              f"the single-run driver {ratios['driver_cpu_vs_bare_native']:.2f}x); target <= 1.5x. 2 threads: "
              f"{ratios['batch_2_threads_wall_speedup']:.2f}x the 1-thread wall rate, using {ratios['batch_2_threads_cores_used']:.2f} "
              f"cores (target >= 1.8x); in the same run two threads of bare native stepping got "
              f"{ratios['bare_native_2_threads_wall_speedup']:.2f}x over one (what the shared machine's second core gave), so the "
              f"batch reached {ratios['batch_thread_scaling_vs_bare_native']:.2f} of the scaling pure C stepping got. "
              f"The batch's Python (mj_step stubbed out) is {100 * ratios['batch_serial_fraction']:.1f} % of its 1-thread CPU: "
              f"the only part the GIL serialises, so on 2 free cores Amdahl's law bounds the 2-thread speed-up at "
              f"{ratios['batch_2_threads_amdahl_bound']:.2f}x (a prediction from a measured fraction, not a measured speed-up). "
              f"Closed-loop path (the {MEMBERS} members' controller files, `ControllerPopulation`, no sensor inputs; each "
              f"thread ticks its own chunk's networks every tick in one compiled call without the GIL, no barrier between "
              f"threads): a member costs "
              f"{ratios['closed_loop_member_cpu_vs_bare_native']:.2f}x bare native `mj_step` of its "
              f"trajectory; 2 threads {ratios['closed_loop_2_threads_wall_speedup']:.2f}x the 1-thread wall rate; all but the physics "
              f"(the Python and the networks' compiled tick, `mj_step` and the fall check stubbed out) is "
              f"{100 * ratios['closed_loop_serial_fraction']:.1f} % of its CPU, were it all serial bounding 2 threads at "
              f"{ratios['closed_loop_2_threads_amdahl_bound']:.2f}x. "
              f"With sensor inputs (5 inputs of every kind, zero gains, so the trajectory is the open loop's): each "
              f"member's sensors read (`SensorReader`: contact forces, ADC noise) and its input term computed, then all "
              f"members' networks in one compiled call: a member costs {ratios['inputs_member_cpu_vs_bare_native']:.2f}x bare native `mj_step` "
              f"({ratios['inputs_member_cpu_vs_compiled_closed_loop']:.2f}x the compiled open-loop path), 2 threads "
              f"{ratios['inputs_2_threads_wall_speedup']:.2f}x (all but the physics {100 * ratios['inputs_serial_fraction']:.1f} % "
              f"of its CPU, mostly the sensor read and input term in Python under the GIL: bound "
              f"{ratios['inputs_2_threads_amdahl_bound']:.2f}x); one `run_closed_loop` (the driver with its recording and "
              f"the sensors) {ratios['run_closed_loop_cpu_vs_bare_native']:.2f}x. "
              "Results are bit-identical to `Simulator.run` (tests/test_physics_batch.py) and a member to `run_closed_loop` "
              "(tests/test_physics_closed_loop.py).",
              "", "The driver's overhead over bare `mj_step` and the servo law is the per-step Python loop: the contact "
              "scan, `mj_contactForce` per contact and the slip Jacobian (`mj_jac`) per foot in contact, and copying "
              "the state out. The pipeline's goal: >= 15 simulated s per CPU s for `Simulator.run`."]
    lines += ga_lines(ga)
    (out / "physics.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    ga_only() if "--ga" in sys.argv[1:] else main()
