"""Kernel benchmark: chromosome evaluations per second of the stage-2 (PHASES) workload.

Workload (issue 2 item 8): the three-neuron network of thesis Figure 46 (docs/model.md#parameter-search) at 0.5 Hz
(window 0 .. 4 s, 2001 steps), population 200 = table13's 0.5 Hz / 90 deg CPG3 row and
199 copies with every gene times U(0, 5), as the GA makes them; CPG1/CPG2 are table12's
0.5 Hz row. One evaluation = one chromosome's PHASES fitness through `cpg.search.objectives.phases`
(Python set-up included). The plain-Python reference (cpg/sim/reference.py) evaluates a sample of
the same chromosomes for exactly the steps the kernel simulated for them (its early exit),
and must give the same fitness. The kernel issue 14 measured (commit BASELINE_COMMIT, read
from git) runs the same workload in the same run, repeats interleaved: their ratio is what
a shared, noisy machine can still compare with that issue's 128k evaluations/s. Also measured, each in a fresh process: numba compile time
(first call with an empty NUMBA_CACHE_DIR) and cached-load time (first call, warm cache).

Roofline (issue 24): the floating-point operations of one neuron-step counted from cpg/sim/equations.py
(`FLOPS_PER_NEURON_STEP`), times the neuron-steps an evaluation simulates, against one core's peak measured
here by two small numba loops compiled as the kernel is (vectorised, no FMA): multiply/add FLOP/s and
divisions/s (the RK4 of dg/dt = -g / tau divides four times a step). The ceiling is the slower of the two
for an evaluation's mix; the report gives the fraction of it reached, per thread count.

Writes reports/benchmarks/kernel.json and kernel.md. Timings are wall-clock (``--cpu-time``: CPU time), best and
median of several repeats; the load average is recorded because the machine may be shared.
"""

from __future__ import annotations

import argparse
import inspect
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

import numba  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from cpg.sim.kernel import Watch, simulate_population, steps_for  # noqa: E402
from cpg.search.objectives import (  # noqa: E402
    CAPTURE, SEQUENCE, STAGE1_GENES, STAGE2_GENES, events_from_spikes, phase_fitness, phases, stage2_arrays,
)

OUT = ROOT / "reports" / "benchmarks"
F, PHASE, POPULATION, SEED = 0.5, 90.0, 200, 2006
REPEATS, POPULATIONS_PER_REPEAT, ORACLE_SAMPLE = 7, 25, 12
THREADS = 2
#: The clock of the kernel timings: wall-clock by default; ``--cpu-time`` takes the process' CPU time
#: (with one thread it barely moves when other jobs share the cores, so same-run ratios stay readable)
CLOCK = time.perf_counter


def workload(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    t12 = pd.read_csv(ROOT / "data" / "thesis" / "table12_stage1_frequency.csv")
    t13 = pd.read_csv(ROOT / "data" / "thesis" / "table13_stage2_phase.csv")
    oscillator = t12[t12.frequency_hz == F][list(STAGE1_GENES)].to_numpy(float)[0]
    trial = t13[(t13.frequency_hz == F) & (t13.phase_deg == PHASE)][list(STAGE2_GENES)].to_numpy(float)[0]
    return oscillator, trial


def population(trial: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    genes = np.repeat(trial[None], POPULATION, axis=0)
    genes[1:] *= rng.uniform(0.0, 5.0, size=(POPULATION - 1, trial.size))
    return genes


#: The kernel as issue 14 measured it (128k evaluations/s): timed in the same run as today's, as the baseline.
BASELINE_COMMIT = "1dd6b1b"
ISSUE_BASELINE_EVALS_PER_S, ISSUE_TARGET_EVALS_PER_S = 128000, 200000


def baseline_kernel(workdir: str, commit: str = BASELINE_COMMIT):
    """cpg/sim/kernel.py at `commit`, imported as its own module (None without git history)."""
    import importlib.util

    try:
        source = subprocess.run(["git", "show", f"{commit}:cpg/sim/kernel.py"], cwd=ROOT, capture_output=True,
                                text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    path = Path(workdir) / "kernel_baseline.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location("kernel_baseline", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules["kernel_baseline"] = module
    spec.loader.exec_module(module)
    return module


def time_both(oscillator, pops, threads: int, baseline, repeats: int = REPEATS) -> tuple[list[float], list[float]]:
    """Evaluations/s of today's kernel and of the baseline through the same objective, repeats interleaved."""
    import cpg.search.objectives as objectives

    takes_spikes = "spikes" in inspect.signature(baseline.simulate_population).parameters

    def baseline_simulate(*args, spikes=True, **kwargs):
        if takes_spikes:
            return baseline.simulate_population(*args, spikes=spikes, **kwargs)
        return baseline.simulate_population(*args, **kwargs)  # 1dd6b1b has no spikes=False: it always writes the raster

    kernels = {"current": objectives.simulate_population, "baseline": baseline_simulate}
    numba.set_num_threads(threads)
    rates = {name: [] for name in kernels}
    try:
        for sim in kernels.values():
            objectives.simulate_population = sim
            phases(pops[0], oscillator, F, PHASE)  # warm (and compile the baseline)
        for _ in range(repeats):
            for name, sim in kernels.items():
                objectives.simulate_population = sim
                t0 = CLOCK()
                for genes in pops:
                    phases(genes, oscillator, F, PHASE)
                rates[name].append(len(pops) * POPULATION / (CLOCK() - t0))
    finally:
        objectives.simulate_population = kernels["current"]
    return rates["current"], rates["baseline"]


def time_kernel(oscillator, pops, threads: int, repeats: int = REPEATS) -> list[float]:
    numba.set_num_threads(threads)
    phases(pops[0], oscillator, F, PHASE)  # warm
    rates = []
    for _ in range(repeats):
        t0 = CLOCK()
        for genes in pops:
            phases(genes, oscillator, F, PHASE)
        rates.append(len(pops) * POPULATION / (CLOCK() - t0))
    return rates


def oracle_fitness(params: np.ndarray, weights: np.ndarray, n_steps: int) -> float:
    from cpg.sim.reference import run as oracle_run

    n = params.shape[0]
    neurons = [dict(zip(("vthresh", "a", "b", "ginc", "d", "tau", "c", "t_reset"), map(float, row))) for row in params]
    links = [(j, i, float(weights[j, i])) for j in range(n) for i in range(n) if weights[j, i] != 0]
    spikes, _, _ = oracle_run(neurons, links, n_steps)
    ev = events_from_spikes(spikes)
    _, c1s, _, c3s = ev.times(0.002)
    return float(phase_fitness(c1s, c3s, F, PHASE))


def time_oracle(oscillator, genes) -> tuple[float, int]:
    """Oracle evaluations/s on a sample, each for the steps the kernel ran; checks the fitness agrees."""
    sample = genes[:ORACLE_SAMPLE]
    params, weights = stage2_arrays(sample, oscillator, F)
    res = simulate_population(params, weights, steps_for(2 / F, 0.002), watch=Watch(SEQUENCE, (CAPTURE,), 2))
    kernel = phases(sample, oscillator, F, PHASE).fitness
    t0 = CLOCK()
    mismatches = 0
    for p in range(len(sample)):
        value = oracle_fitness(params[p], weights[p], int(res.steps_run[p]))
        mismatches += not (value == kernel[p] or (np.isinf(kernel[p]) and res.diverged[p, 0] >= 0))
    return len(sample) / (CLOCK() - t0), mismatches


#: Floating-point operations of one simulated neuron-step (cpg/sim/equations.py, split integrator, no spike):
#: input_current 1 add; rk4_step: dv_dt (a + I - b v - g (v - d): 2 mul, 4 add/sub) at 4 stages = 24,
#: the stage points v0 + half k1, v0 + half k2, v0 + h k3 = 6, dg_dt (-g / tau: 1 division, the sign flip
#: not counted) at 4 stages = 4, its stage points = 6, each combination x0 + sixth (k1 + 2 k2 + 2 k3 + k4)
#: = 7, twice = 14; fire: t_fire + h = 1 (its two comparisons not counted). Of the 56, 4 are divisions.
FLOPS_PER_NEURON_STEP = {"mul_add_sub": 52, "div": 4}


@numba.njit(error_model="numpy")
def _peak_mul_add(y, rounds):  # pragma: no cover - compiled
    """Independent multiply-add chains, vectorised by LLVM (as numba compiles: no FMA): the mul/add peak."""
    a, b = 0.999999, 1e-7
    n = y.shape[1]
    for _ in range(rounds):
        for i in range(n):
            x0 = y[0, i]; x1 = y[1, i]; x2 = y[2, i]; x3 = y[3, i]  # noqa: E702
            for _k in range(4):
                x0 = x0 * a + b; x1 = x1 * a + b; x2 = x2 * a + b; x3 = x3 * a + b  # noqa: E702
            y[0, i] = x0; y[1, i] = x1; y[2, i] = x2; y[3, i] = x3  # noqa: E702
    return 32 * n * rounds


@numba.njit(error_model="numpy")
def _peak_div(y, t, rounds):  # pragma: no cover - compiled
    """Independent division chains, vectorised: the division peak (dg/dt = -g / tau divides four times a step)."""
    n = y.shape[1]
    for _ in range(rounds):
        for i in range(n):
            c = t[i]
            x0 = y[0, i]; x1 = y[1, i]; x2 = y[2, i]; x3 = y[3, i]  # noqa: E702
            for _k in range(2):
                x0 = x0 / c; x1 = x1 / c; x2 = x2 / c; x3 = x3 / c  # noqa: E702
            y[0, i] = x0; y[1, i] = x1; y[2, i] = x2; y[3, i] = x3  # noqa: E702
    return 8 * n * rounds


def peak_rates(repeats: int = 5) -> dict:
    """One core's measured peak: float64 multiply/add FLOP/s and divisions/s (best of `repeats`, CPU time)."""
    y, t = np.full((4, 64), 1.0), np.full(64, 1.0000001)
    rates = {}
    for name, f, args in (("mul_add_flops_per_s", _peak_mul_add, (y, 100000)), ("div_per_s", _peak_div, (y, t, 20000))):
        f(*args[:-1], 2)
        best = 0.0
        for _ in range(repeats):
            t0 = time.process_time()
            n = f(*args)
            best = max(best, n / max(time.process_time() - t0, 1e-9))
        rates[name] = best
    asm = list(_peak_mul_add.inspect_asm().values())[0]
    rates["vectorised"] = "vmulpd\t%ymm" in asm and "vfmadd" not in asm
    return rates


def roofline(rate_evals_per_s: float, threads: int, mean_steps: float, shared_steps_per_member: float, peak: dict) -> dict:
    """FLOPs per evaluation and the fraction of the machine's measured peak that `rate_evals_per_s` reaches.

    The peak of `threads` cores is `threads` times one core's (measured alone: on a shared machine a
    two-thread peak measures the other jobs as much as the cores).
    """
    steps = mean_steps + shared_steps_per_member
    flops = sum(FLOPS_PER_NEURON_STEP.values()) * steps
    divs = FLOPS_PER_NEURON_STEP["div"] * steps
    mul_add = FLOPS_PER_NEURON_STEP["mul_add_sub"] * steps
    # the two kinds run on different units: the slower one bounds an evaluation
    per_core_ceiling = 1.0 / max(mul_add / peak["mul_add_flops_per_s"], divs / peak["div_per_s"])
    return {
        "flops_per_neuron_step": FLOPS_PER_NEURON_STEP, "neuron_steps_per_evaluation": steps,
        "flops_per_evaluation": flops, "threads": threads,
        "achieved_flops_per_s": flops * rate_evals_per_s,
        "peak_mul_add_flops_per_s": peak["mul_add_flops_per_s"] * threads, "peak_div_per_s": peak["div_per_s"] * threads,
        "fraction_of_mul_add_peak": mul_add * rate_evals_per_s / (peak["mul_add_flops_per_s"] * threads),
        "fraction_of_div_peak": divs * rate_evals_per_s / (peak["div_per_s"] * threads),
        "ceiling_evals_per_s": per_core_ceiling * threads,
        "fraction_of_ceiling": rate_evals_per_s / (per_core_ceiling * threads),
        "peak_vectorised_without_fma": peak["vectorised"],
    }


FIRST_CALL = """
import time, sys
t0 = time.perf_counter()
import numpy as np
from cpg.search.objectives import phases, oscillations
t1 = time.perf_counter()
genes = np.array([[2.17, 113.91, 3.82, 0.07, -140.49, 0.43, -5925.0]] * 200)
osc = np.array([0.94, 156.49, 34.09, 0.02, -63.27, 1.96, -1535.0])
phases(genes, osc, 0.5, 90.0)
oscillations(np.repeat(osc[None], 200, axis=0), 0.5)
phases(genes, osc, 0.5, 90.0, integrator="joint")
t2 = time.perf_counter()
print(t1 - t0, t2 - t1)
"""


WAIT_POLICY_RUN = """
import json, sys
sys.path.insert(0, {bench!r})
import numpy as np
import bench_kernel as bk
rng = np.random.default_rng(bk.SEED)
oscillator, trial = bk.workload(rng)
pops = [bk.population(trial, rng) for _ in range(bk.POPULATIONS_PER_REPEAT)]
print(json.dumps(bk.time_kernel(oscillator, pops, {threads}, {repeats})))
"""


def wait_policies(threads: int, repeats: int, rounds: int = 3) -> dict:
    """Wall-clock evaluations/s with OpenMP's idle workers spinning (ACTIVE) and sleeping (PASSIVE, the
    kernel's default), each in a fresh process (the policy is read once), the two alternating `rounds` times."""
    rates = {"ACTIVE": [], "PASSIVE": []}
    load_before = os.getloadavg()
    for _ in range(rounds):
        for policy in rates:
            env = dict(os.environ, OMP_WAIT_POLICY=policy, PYTHONPATH=str(ROOT))
            code = WAIT_POLICY_RUN.format(bench=str(ROOT / "benchmarks"), threads=threads, repeats=repeats)
            out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True,
                                 cwd=ROOT)
            rates[policy] += json.loads(out.stdout.strip().splitlines()[-1])
    return {
        "threads": threads, "repeats_per_round": repeats, "rounds": rounds, "clock": "wall-clock",
        "evals_per_s": {p: {"best": max(r), "median": statistics.median(r), "all": r} for p, r in rates.items()},
        "ratio_passive_over_active": {"best": max(rates["PASSIVE"]) / max(rates["ACTIVE"]),
                                      "median": statistics.median(rates["PASSIVE"]) / statistics.median(rates["ACTIVE"])},
        "load_average_before": load_before, "load_average_after": os.getloadavg(),
        "measured_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }


def wait_policy_markdown(r: dict) -> str:
    e, q = r["evals_per_s"], r["ratio_passive_over_active"]
    return f"""# Kernel benchmark: OpenMP wait policy

Stage-2 workload as in kernel.md, {r['threads']} threads, wall-clock, each policy in a fresh process,
the two alternating {r['rounds']} times ({r['repeats_per_round']} repeats each). Measured {r['measured_at']};
load average before {r['load_average_before'][0]:.2f}, after {r['load_average_after'][0]:.2f} (the machine is shared:
the policy matters when other jobs hold the cores).

| OMP_WAIT_POLICY | evaluations/s (best / median) |
| --- | --- |
| ACTIVE (idle workers spin) | {e['ACTIVE']['best']:,.0f} / {e['ACTIVE']['median']:,.0f} |
| PASSIVE (idle workers sleep; the kernel's default) | {e['PASSIVE']['best']:,.0f} / {e['PASSIVE']['median']:,.0f} |
| PASSIVE / ACTIVE, same run (best / median) | {q['best']:.2f}x / {q['median']:.2f}x |
"""


def first_call(cache_dir: str) -> tuple[float, float]:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir, PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-c", FIRST_CALL], env=env, capture_output=True, text=True, check=True, cwd=ROOT)
    import_s, call_s = map(float, out.stdout.split())
    return import_s, call_s


def machine() -> dict:
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "logical_cpus": os.cpu_count(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "numba_threading_layer": numba.threading_layer(),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--baseline", default=BASELINE_COMMIT,
                        help=f"commit whose kernel runs interleaved with today's (default {BASELINE_COMMIT}, issue 14's); "
                             "another commit writes kernel_vs_<commit>.json/.md instead of kernel.json/.md")
    parser.add_argument("--threads", type=int, default=THREADS, help=f"numba threads (default {THREADS})")
    parser.add_argument("--repeats", type=int, default=REPEATS, help=f"timed repeats (default {REPEATS})")
    parser.add_argument("--cpu-time", action="store_true",
                        help="time the kernel runs by process CPU time instead of wall-clock (for a loaded machine)")
    parser.add_argument("--wait-policy", action="store_true",
                        help="only compare OpenMP's wait policies (ACTIVE, PASSIVE) on --threads threads: "
                             "writes kernel_wait_policy.json/.md")
    args = parser.parse_args()
    commit, repeats = args.baseline, max(1, args.repeats)
    if args.wait_policy:
        r = wait_policies(max(1, args.threads), repeats)
        OUT.mkdir(parents=True, exist_ok=True)
        (OUT / "kernel_wait_policy.json").write_text(json.dumps(r, indent=2) + "\n")
        (OUT / "kernel_wait_policy.md").write_text(wait_policy_markdown(r))
        print(wait_policy_markdown(r))
        return 0
    global CLOCK
    CLOCK = time.process_time if args.cpu_time else time.perf_counter
    rng = np.random.default_rng(SEED)
    oscillator, trial = workload(rng)
    pops = [population(trial, rng) for _ in range(POPULATIONS_PER_REPEAT)]
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as cache:
        cold = first_call(cache)
        warm = first_call(cache)
    threads = max(1, min(args.threads, numba.config.NUMBA_NUM_THREADS))
    kernel = time_kernel(oscillator, pops, threads, repeats)
    kernel_1 = time_kernel(oscillator, pops, 1, repeats)
    with tempfile.TemporaryDirectory() as scratch:
        baseline = baseline_kernel(scratch, commit)
        paired = time_both(oscillator, pops, threads, baseline, repeats) if baseline else None
    oracle_rate, mismatches = time_oracle(oscillator, pops[0])
    numba.set_num_threads(threads)
    scores = phases(pops[0], oscillator, F, PHASE)
    params, weights = stage2_arrays(pops[0], oscillator, F)
    steps = simulate_population(params, weights, 2001, watch=Watch(SEQUENCE, (CAPTURE,), 2)).steps_run
    best, median = max(kernel), statistics.median(kernel)
    peak = peak_rates()
    shared_steps = 2 * steps_for(2 / F, 0.002) / POPULATION  # CPG1 and CPG2, simulated once per population
    result = {
        "workload": {
            "objective": "stage-2 PHASES", "frequency_hz": F, "phase_deg": PHASE, "population": POPULATION,
            "window_steps": steps_for(2 / F, 0.002), "mean_steps_simulated": float(steps.mean()),
            "members_meeting_1deg2": int((scores.fitness < 1).sum()), "seed": SEED,
            "evaluations_per_repeat": POPULATIONS_PER_REPEAT * POPULATION, "repeats": repeats,
        },
        "kernel_threads": threads,
        "clock": "process CPU time" if CLOCK is time.process_time else "wall-clock",
        "kernel_evals_per_s": {"best": best, "median": median, "all": kernel},
        "kernel_1_thread_evals_per_s": {"best": max(kernel_1), "median": statistics.median(kernel_1)},
        "baseline": None if paired is None else {
            "commit": commit, "kernel_evals_per_s": max(paired[0]), "baseline_evals_per_s": max(paired[1]),
            "ratio_best": max(paired[0]) / max(paired[1]),
            "ratio_median": statistics.median(paired[0]) / statistics.median(paired[1]),
        },
        "oracle_evals_per_s": oracle_rate,
        "oracle_sample": ORACLE_SAMPLE,
        "oracle_fitness_mismatches": mismatches,
        "speedup_vs_oracle": {"best": best / oracle_rate, "median": median / oracle_rate},
        "targets": {"evals_per_s": 100000, "speedup": 300},
        "roofline": roofline(best, threads, float(steps.mean()), shared_steps, peak),
        "roofline_1_thread": roofline(max(kernel_1), 1, float(steps.mean()), shared_steps, peak),
        "numba_compile_s": cold[1], "numba_cached_load_s": warm[1],
        "import_s": {"cold_cache": cold[0], "warm_cache": warm[0]},
        "load_average_before": load_before, "load_average_after": os.getloadavg(),
        "machine": machine(),
        "measured_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    OUT.mkdir(parents=True, exist_ok=True)
    name = "kernel" if commit == BASELINE_COMMIT else f"kernel_vs_{commit}"
    (OUT / f"{name}.json").write_text(json.dumps(result, indent=2) + "\n")
    (OUT / f"{name}.md").write_text(markdown(result))
    print(markdown(result))
    return 1 if mismatches else 0


def baseline_rows(r: dict) -> str:
    """Today's kernel against the baseline commit, interleaved in this run (a ratio survives a noisy machine)."""
    b = r["baseline"]
    if b is None:
        return "| kernel vs the baseline commit | not measured (no git history) | |\n"
    rows = (f"| kernel / baseline kernel ({b['commit']}), {r['kernel_threads']} threads, repeats interleaved, "
            f"evaluations/s (best) | {b['kernel_evals_per_s']:,.0f} / {b['baseline_evals_per_s']:,.0f} | |\n"
            f"| kernel / baseline, same run (best / median) | {b['ratio_best']:.2f}x / {b['ratio_median']:.2f}x | ")
    if b["commit"] != BASELINE_COMMIT:
        return rows + "1.00x = the same speed as that commit's kernel |\n"
    need = ISSUE_TARGET_EVALS_PER_S / ISSUE_BASELINE_EVALS_PER_S
    verdict = "meets" if b["ratio_best"] >= need else "BELOW"
    return rows + (f">= {need:.2f}x ({verdict}): issue 14's {ISSUE_TARGET_EVALS_PER_S:,} from the baseline's "
                   f"{ISSUE_BASELINE_EVALS_PER_S:,} |\n")


def roofline_rows(r: dict) -> str:
    """FLOPs per evaluation, the measured peak and the fraction of it reached (absent in reports written before)."""
    if "roofline" not in r:
        return ""
    rows = ""
    for q in (r["roofline"], r["roofline_1_thread"])[: 1 if r["kernel_threads"] == 1 else 2]:
        rows += (f"| roofline, {q['threads']} thread(s): achieved / measured mul-add peak, GFLOP/s | "
                 f"{q['achieved_flops_per_s'] / 1e9:.1f} / {q['peak_mul_add_flops_per_s'] / 1e9:.1f} "
                 f"({100 * q['fraction_of_mul_add_peak']:.0f}% of mul-add, {100 * q['fraction_of_div_peak']:.0f}% of "
                 f"division peak) | |\n"
                 f"| roofline, {q['threads']} thread(s): ceiling from the peaks, evaluations/s | "
                 f"{q['ceiling_evals_per_s']:,.0f} ({100 * q['fraction_of_ceiling']:.0f}% reached) | |\n")
    q = r["roofline"]
    return (f"| FLOPs per evaluation ({sum(q['flops_per_neuron_step'].values())} per neuron-step, "
            f"{q['flops_per_neuron_step']['div']} of them divisions; {q['neuron_steps_per_evaluation']:.0f} neuron-steps) | "
            f"{q['flops_per_evaluation']:,.0f} | |\n" + rows)


def markdown(r: dict) -> str:
    w = r["workload"]
    ok = lambda value, target: "meets" if value >= target else "BELOW"  # noqa: E731
    k, s = r["kernel_evals_per_s"], r["speedup_vs_oracle"]
    return f"""# Kernel benchmark

Stage-2 PHASES workload: population {w['population']} of the three-neuron network at {w['frequency_hz']} Hz,
target {w['phase_deg']} deg, window {w['window_steps']} steps (members stop early once their score is fixed:
{w['mean_steps_simulated']:.0f} steps on average). {w['evaluations_per_repeat']} evaluations per repeat, {w['repeats']} repeats,
timed by {r.get('clock', 'wall-clock')}.
Measured {r['measured_at']} on {r['machine']['cpu']} ({r['machine']['logical_cpus']} logical CPUs,
numba {r['machine']['numba']}, threading layer {r['machine']['numba_threading_layer']}); load average
before {r['load_average_before'][0]:.2f}, after {r['load_average_after'][0]:.2f} (the machine may be shared).

| measure | value | target |
| --- | --- | --- |
| kernel, {r['kernel_threads']} threads, evaluations/s (best / median) | {k['best']:,.0f} / {k['median']:,.0f} | >= 100,000 ({ok(k['best'], 100000)}) |
| kernel, 1 thread, evaluations/s (best / median) | {r['kernel_1_thread_evals_per_s']['best']:,.0f} / {r['kernel_1_thread_evals_per_s']['median']:,.0f} | |
{baseline_rows(r)}| plain-Python oracle, evaluations/s ({r['oracle_sample']} members, same steps) | {r['oracle_evals_per_s']:,.2f} | |
| speed-up kernel / oracle (best / median) | {s['best']:,.0f}x / {s['median']:,.0f}x | >= 300x ({ok(s['best'], 300)}) |
| oracle fitness mismatches | {r['oracle_fitness_mismatches']} | 0 |
{roofline_rows(r)}| numba compile, first call, empty cache | {r['numba_compile_s']:.2f} s | |
| first call, warm cache (cached load) | {r['numba_cached_load_s']:.2f} s | |
| import cpg (cold / warm cache) | {r['import_s']['cold_cache']:.2f} / {r['import_s']['warm_cache']:.2f} s | |
"""


if __name__ == "__main__":
    sys.exit(main())
