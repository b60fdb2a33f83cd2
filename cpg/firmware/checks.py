"""The pipeline's firmware checks: export + build per format, equivalence, budgets, the soft-float model.

`export_and_build` writes one format's directory and builds what the machine can build,
recording in ``status.json`` what was not built and why (a machine without the cross
toolchains still runs the rest of the pipeline). `check_controller` then compares every
format's host build with the Python float64 backend and runs the emulated budgets.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from cpg.errors import UserError
from cpg.firmware import build
from cpg.firmware.compare import agreement
from cpg.firmware.export import MAX_RANGE_RUN_UPDATES, ServoCalibration, check_range_run, export
from cpg.firmware.fixed import FixedSettings
from cpg.sim.backends import make_instance
from cpg.sim.instance import Run


def pins_from_table03(path: str | Path) -> dict[str, int]:
    """joint -> HAL servo channel (OC1..OC4 -> 0..3) from the thesis' table03."""
    table = pd.read_csv(path)
    pwm = table[table.function == "pwm"]
    return {row.signal: int(str(row.pin_name)[2:]) - 1 for row in pwm.itertuples()}


def export_and_build(controller, fmt: str, out_dir: str | Path, cfg: dict, source: str | Path) -> dict:
    """Export, then make every configured target whose tools exist; returns (and writes) the status."""
    fixed = FixedSettings(cfg["headroom"], cfg["min_v_resolution"], cfg["min_filter_bits"])
    cal = ServoCalibration()  # the servos' nominal mapping (cpg.robot.servos), the link's, until measured
    status = {"format": fmt, "built": [], "not_built": {}, "refused": None}
    out = Path(out_dir)
    check_range_run(controller, fmt, cfg["range_run_s"], measure=False)  # a bad config fails the job
    try:
        # check_controller measures every built format against float64 over equivalence_s and the
        # report states the targets met or missed, so the export itself neither measures nor refuses
        export(controller, fmt, out, source=source, range_duration_s=cfg["range_run_s"], fixed_settings=fixed,
               calibration=cal, servo_channels=pins_from_table03(cfg["pins"]), tolerance_deg=None, measure=False)
    except UserError as exc:  # a controller that cannot fit: reported, not fatal for the pipeline
        out.mkdir(parents=True, exist_ok=True)
        status["refused"] = str(exc)
        (out / "status.json").write_text(json.dumps(status, indent=1))
        return status
    for target in cfg["targets"]:
        missing = build.missing_tools(target)
        if missing:
            status["not_built"][target] = f"missing {', '.join(missing)}"
            continue
        build.make(out, target, BENCH_TICKS=cfg["bench_ticks"][target] if target != "host" else 1)
        status["built"].append(target)
    (out / "status.json").write_text(json.dumps(status, indent=1))
    return status


def soft_float_ops(controller) -> dict[str, int]:
    """Float operations of one tick of the float core (counted from firmware/core/cpg_core.c).

    Per neuron update (split RK4): 31 add/sub, 20 mul, 4 div, 2 compares, one add per active
    input (counted as all links); per joint and update: 6 add/sub + one per readout term,
    6 mul + one per term, 2 div, 2 compares. Per joint and tick: 2 add, 1 mul, 1 div, 2 compares.
    """
    n, J, S = controller.network.n, len(controller.joints), controller.steps_per_tick
    links = int(np.count_nonzero(controller.network.weights()))
    terms = sum(len(j.terms) for j in controller.joints)
    return {
        "add": S * (31 * n + links + 6 * J + terms) + 2 * J,
        "mul": S * (20 * n + 6 * J + terms) + J,
        "div": S * (4 * n + 2 * J) + J,
        "cmp": S * (2 * n + 2 * J) + 2 * J,
    }


def soft_float_ms(ops: dict[str, int], cycles: dict[str, float], mips: float) -> float:
    """Predicted ms per tick on a float-less chip: operations x library cycles / instruction rate."""
    return 1e3 * sum(ops[k] * cycles[k] for k in ops) / (mips * 1e6)


def check_controller(controller, exports: dict[str, Path], cfg: dict) -> tuple[dict, pd.DataFrame, object]:
    """Equivalence of every built format against the numba float64 backend, budgets and sizes.

    Returns (checks, angles table of the first seconds: Python float64 and C fixed, the fixed C run)."""
    updates = cfg["equivalence_s"] / controller.network.h * controller.network.n
    if not (math.isfinite(updates) and 0 < updates <= MAX_RANGE_RUN_UPDATES):
        raise UserError(f"firmware.equivalence_s = {cfg['equivalence_s']!r} s: {updates:.3g} neuron updates of "
                        f"{controller.name!r} per format, outside (0, {MAX_RANGE_RUN_UPDATES:.0e}] (the range run's limit)")
    ticks = int(round(cfg["equivalence_s"] / controller.servo_tick_s))
    ref = make_instance(controller, backend="numba").run(ticks)
    checks = {"controller": controller.name, "neurons": controller.network.n, "joints": controller.joint_names,
              "ticks": ticks, "formats": {}}
    c_run = None
    for fmt, d in exports.items():
        status = json.loads((Path(d) / "status.json").read_text())
        entry = {"status": status}
        checks["formats"][fmt] = entry
        if status["refused"] or "host" not in status["built"]:
            continue
        angles_csv, spikes_csv = Path(d) / "host_angles.csv", Path(d) / "host_spikes.csv"
        build.run_host(d, ticks, angles_csv, spikes_csv)
        a, s = pd.read_csv(angles_csv), pd.read_csv(spikes_csv)
        cmd = a[[f"{j}_deg" for j in controller.joint_names]].to_numpy()
        raster = np.zeros_like(ref.raster)
        index = {name: i for i, name in enumerate(controller.network.names)}
        raster[s.step.to_numpy(), s.neuron.map(index).to_numpy()] = 1
        entry["agreement"] = agreement(ref.raster, ref.commands_deg, raster, cmd, controller.servo_tick_s).to_dict()
        entry["bit_identical"] = bool(np.array_equal(raster, ref.raster) and np.array_equal(cmd, ref.commands_deg))
        if fmt == "fixed":
            c_run = (raster, cmd)
        entry["targets"] = {}
        for target in ("cortex-m3", "avr"):
            if target not in status["built"]:
                continue
            res = (build.run_cortex_m3 if target == "cortex-m3" else build.run_avr)(d)
            elf = Path(d) / "build" / target / "cpg_bench.elf"
            entry["targets"][target] = {
                **res.__dict__, "elf": build.size(elf, target).__dict__,
                "tick_path": build.tick_path_size(d, target).__dict__,
                "float_symbols": build.float_symbols(d, target),
            }
    n_show = int(round(cfg["plot_s"] / controller.servo_tick_s))
    table = pd.DataFrame({"time_s": ref.time_s[:n_show]})
    for k, j in enumerate(controller.joint_names):
        table[f"{j}_python_deg"] = ref.commands_deg[:n_show, k]
        if c_run is not None:
            table[f"{j}_c_fixed_deg"] = c_run[1][:n_show, k]
    checks["soft_float_ops_per_tick"] = soft_float_ops(controller)
    return checks, table, c_run


def firmware_run(controller, c_run: tuple[np.ndarray, np.ndarray] | None) -> Run:
    """The fixed-point C run (raster, commands) of `check_controller` as a Run to record; without a fixed-point host build
    on this machine an empty run (one tick, no spikes), so the recordings say so by being empty."""
    if c_run is None:
        c_run = (np.zeros((controller.steps_per_tick, controller.network.n), dtype=np.uint8),
                 np.zeros((1, len(controller.joints))))
    raster, commands = c_run
    return Run(controller.initial_state().step, controller.steps_per_tick, controller.network.h, raster, commands, commands,
               np.zeros(commands.shape, dtype=bool))


def report_rows(checks: list[dict], cfg: dict) -> tuple[list[dict], list[dict], list[dict], list[str]]:
    """(equivalence rows, budget rows, thesis-comparison rows, notes) of the report section."""
    budget, goal, model = cfg["budget"], cfg["error_targets"], cfg["soft_float_model"]
    yes = lambda ok: "yes" if ok else "no"  # noqa: E731
    eq_rows, cost_rows, notes = [], [], []
    for c in checks:
        for fmt, e in c["formats"].items():
            st = e["status"]
            if st["refused"]:
                notes.append(f"{c['controller']} {fmt}: refused: {st['refused']}")
            for target, why in st["not_built"].items():
                notes.append(f"{c['controller']} {fmt}: {target} not built ({why})")
            if "agreement" in e:
                a = e["agreement"]
                ok = a["max_angle_error_deg"] <= goal["max_deg"] and a["rms_angle_error_deg"] <= goal["rms_deg"] \
                    and a["frequency_error"] <= goal["frequency"]
                step = a["first_divergence_step"]
                eq_rows.append({"controller": c["controller"], "format": fmt, "spikes": a["test_spikes"],
                                "exact": a["exact"], "within 1": a["within_1"], "within 2": a["within_2"],
                                "first divergence": "never" if step is None else f"update {step}",
                                "max error (deg)": a["max_angle_error_deg"], "RMS (deg)": a["rms_angle_error_deg"],
                                "frequency error": a["frequency_error"], "bit-identical": yes(e["bit_identical"]),
                                "targets met": yes(ok)})
            for target, r in e.get("targets", {}).items():
                limit = budget["cortex_m3_instructions"] if target == "cortex-m3" else \
                    budget["avr_cycles"] * budget["avr_fraction"]
                cost_rows.append({"controller": c["controller"], "format": fmt, "target": target, "unit": r["unit"],
                                  "mean per tick": r["mean_per_tick"], "worst tick": r["max_per_tick"],
                                  "budget": limit, "within": yes(r["max_per_tick"] <= limit),
                                  "flash (B)": r["elf"]["flash"], "RAM (B)": r["elf"]["ram"],
                                  "tick path flash (B)": r["tick_path"]["flash"], "float calls": len(r["float_symbols"])})
    dspic = budget["dspic_cycles_per_tick"]
    thesis_rows = [{"quantity": "work per 20 ms tick on the dsPIC30F4011 (float)", "thesis": cfg["thesis"]["tick_work_ms"],
                    "ours": "", "unit": "ms", "note": "the thesis' human controller ran as a table from the PC"}]
    for c in checks:
        pred = soft_float_ms(c["soft_float_ops_per_tick"], model["cycles"], model["mips"])
        fixed = c["formats"].get("fixed", {}).get("targets", {}).get("cortex-m3")
        thesis_rows.append({
            "quantity": f"{c['controller']}: float (soft-float model) / fixed point (M3 instructions at {model['mips']:g} MIPS)",
            "thesis": f"{pred:.1f} (model)", "unit": "ms",
            "ours": f"{1e3 * fixed['mean_per_tick'] / (model['mips'] * 1e6):.2f}" if fixed else "not built",
            "note": f"{100 * fixed['mean_per_tick'] / dspic:.1f} % of {dspic} cycles" if fixed else ""})
    return eq_rows, cost_rows, thesis_rows, notes
