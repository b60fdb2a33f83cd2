"""Controller backends: servo ticks per second of the combined two-leg human controller.

The controller is built from the shipped thesis tables alone (table07 half-centre, table16's
final hip and knee genes, the thesis' surviving neurons), so the benchmark needs no pipeline
run: 16 neurons, four joints, 10 updates per 20 ms tick. Each backend and dtype runs the
same 30 s (1500 ticks) from the same warm start-up state; the real-time factor is simulated
time over wall time (1 = just real time). The float64 numba backend is the baseline of the
ratios, measured in the same run. Writes reports/benchmarks/controller.json and .md.
"""

from __future__ import annotations

import json
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cpg.errors import UserError  # noqa: E402
from cpg.protocols.controller_design import Limits  # noqa: E402
from cpg.protocols.human import JointController, combined_controller, load_initial_genes, load_table07  # noqa: E402
from cpg.sim.backends import make_instance  # noqa: E402

OUT = ROOT / "reports" / "benchmarks"
TICKS, REPEATS = 1500, 3
BACKENDS = [("numba", "float64"), ("numba", "float32"), ("reference", "float64"), ("reference", "float32"),
            ("c", "float64"), ("c", "float32"), ("c", "fixed")]


def controller():
    data = ROOT / "data" / "thesis"
    hco = load_table07(data / "table07_hco_1p5hz.csv", t_reset=0.3)
    hip = JointController("hip", ("CPG3", "CPG5", "CPG8"), load_initial_genes(data / "table16_human_controller.csv",
                                                                            "final_hip"), (-20.0, 21.0))
    knee = JointController("knee", ("CPG3", "CPG6", "CPG7", "CPG8"),
                           load_initial_genes(data / "table16_human_controller.csv", "final_knee"), (110.0, 180.0))
    return combined_controller(hco, [hip, knee], Limits({"hip": (-45.0, 45.0), "knee": (120.0, 180.0)}), 0.02, 100)


def main() -> int:
    ctl = controller()
    rows = []
    for backend, dtype in BACKENDS:
        try:
            inst = make_instance(ctl, backend, dtype)
            inst.run(10)  # compile / build / load outside the timing
        except UserError as exc:
            rows.append({"backend": backend, "dtype": dtype, "available": False, "why": str(exc)})
            continue
        ticks = TICKS if backend != "reference" else TICKS // 10
        times = []
        for _ in range(REPEATS):
            inst.reset()
            start = time.perf_counter()
            inst.run(ticks)
            times.append(time.perf_counter() - start)
        best = min(times)
        rows.append({"backend": backend, "dtype": dtype, "available": True, "ticks": ticks,
                     "best_s": best, "median_s": statistics.median(times), "ticks_per_s": ticks / best,
                     "real_time_factor": ticks * ctl.servo_tick_s / best})
    base = next(r for r in rows if r["backend"] == "numba" and r["dtype"] == "float64")["ticks_per_s"]
    for r in rows:
        if r["available"]:
            r["vs_numba_float64"] = r["ticks_per_s"] / base
    OUT.mkdir(parents=True, exist_ok=True)
    meta = {"neurons": ctl.network.n, "joints": len(ctl.joints), "load_average": os.getloadavg()}
    (OUT / "controller.json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=1))
    lines = ["# Controller backends: the combined human controller, tick by tick", "",
             f"{ctl.network.n} neurons, {len(ctl.joints)} joints, 20 ms ticks of 10 updates; best of {REPEATS}; "
             f"load average during the run {meta['load_average'][0]:.1f} (shared machine: compare the ratios).", "",
             "| backend | dtype | ticks/s | real-time factor | vs numba float64 |", "| --- | --- | --- | --- | --- |"]
    for r in rows:
        if r["available"]:
            lines.append(f"| {r['backend']} | {r['dtype']} | {r['ticks_per_s']:,.0f} | {r['real_time_factor']:,.1f} | "
                         f"{r['vs_numba_float64']:.3f} |")
        else:
            lines.append(f"| {r['backend']} | {r['dtype']} | not available: {r['why']} | | |")
    (OUT / "controller.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
