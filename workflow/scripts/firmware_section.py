"""Rule firmware: the report section (budgets, sizes, equivalence, C vs Python angles, the thesis' 21 ms)."""

import json
from pathlib import Path

import matplotlib
import pandas as pd

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from cpg.firmware.checks import soft_float_ms  # noqa: E402
from cpg.pipeline import setup  # noqa: E402
from cpg.reporting import comparison_table, figure, html_table, paragraph, write_section  # noqa: E402

smk = snakemake  # noqa: F821 (injected by Snakemake)
log = setup(smk)
cfg = smk.config["firmware"]
budget, goal, model = cfg["budget"], cfg["error_targets"], cfg["soft_float_model"]
checks = [json.loads(Path(p).read_text()) for p in smk.input.checks]
yes = lambda ok: "yes" if ok else "no"  # noqa: E731
eq_rows, cost_rows, notes, summary = [], [], [], {}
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
            first = "never" if a["first_divergence_step"] is None else f"{a['first_divergence_step'] * 0.002:.2f} s"
            eq_rows.append({"controller": c["controller"], "format": fmt, "spikes": a["test_spikes"],
                            "exact": a["exact"], "within 1": a["within_1"], "within 2": a["within_2"],
                            "first divergence": first, "max error (deg)": a["max_angle_error_deg"],
                            "RMS (deg)": a["rms_angle_error_deg"], "frequency error": a["frequency_error"],
                            "bit-identical": yes(e["bit_identical"]), "targets met": yes(ok)})
        for target, r in e.get("targets", {}).items():
            limit = budget["cortex_m3_instructions"] if target == "cortex-m3" else budget["avr_cycles"] * budget["avr_fraction"]
            cost_rows.append({"controller": c["controller"], "format": fmt, "target": target, "unit": r["unit"],
                              "mean per tick": r["mean_per_tick"], "worst tick": r["max_per_tick"],
                              "budget": limit, "within": yes(r["max_per_tick"] <= limit),
                              "flash (B)": r["elf"]["flash"], "RAM (B)": r["elf"]["ram"],
                              "tick path flash (B)": r["tick_path"]["flash"], "float calls": len(r["float_symbols"])})
    summary[c["controller"]] = c
dspic = budget["dspic_cycles_per_tick"]
thesis_rows = [{"quantity": "work per 20 ms tick on the dsPIC30F4011", "thesis": cfg["thesis"]["tick_work_ms"], "unit": "ms",
                "ours": "see below", "note": "thesis: float, the PC replayed the human controller's table"}]
for c in checks:
    pred = soft_float_ms(c["soft_float_ops_per_tick"], model["cycles"], model["mips"])
    fixed = c["formats"].get("fixed", {}).get("targets", {}).get("cortex-m3")
    ours = f"{1e3 * fixed['mean_per_tick'] / (model['mips'] * 1e6):.2f}" if fixed else "not built"
    thesis_rows.append({"quantity": f"{c['controller']}: soft-float model / fixed point (M3 instructions at {model['mips']:g} MIPS)",
                        "thesis": f"model {pred:.1f}", "ours": ours, "unit": "ms",
                        "note": f"{100 * fixed['mean_per_tick'] / dspic:.1f} % of {dspic} cycles" if fixed else ""})
angles = pd.read_csv(smk.input.angles[0])
cols = [c for c in angles.columns if c.endswith("_python_deg")]
fig, axes = plt.subplots(len(cols), 1, figsize=(8, 1.8 * len(cols)), sharex=True, squeeze=False)
for ax, col in zip(axes[:, 0], cols):
    ax.plot(angles.time_s, angles[col], label="Python float64", lw=2, color="0.7")
    cfix = col.replace("_python_deg", "_c_fixed_deg")
    if cfix in angles:
        ax.plot(angles.time_s, angles[cfix], label="C fixed point", lw=0.8, color="C3")
        diff = ax.twinx()
        diff.plot(angles.time_s, angles[cfix] - angles[col], lw=0.5, color="C0")
        diff.set_ylabel("C - Python (deg)", fontsize=7, color="C0")
    ax.set_ylabel(col.replace("_python_deg", "").replace("_", " ") + " (deg)")
axes[0, 0].legend(loc="upper right", fontsize=7)
axes[-1, 0].set_xlabel("time (s)")
fig.tight_layout()
fig.savefig(smk.output.figure, dpi=110)
Path(smk.output.summary).write_text(json.dumps(summary, indent=1, default=float) + "\n")
write_section(
    smk.output.section, "firmware", "Firmware: the controller on the microcontroller",
    paragraph(f"Every controller the pipeline writes, exported as C (docs/firmware.md) and run for {cfg['equivalence_s']} s "
              "against the Python float64 backend; budgets from QEMU instruction counts (Cortex-M3) and simavr cycles (AVR)."),
    html_table(eq_rows, caption="Equivalence with the Python float64 backend (spike agreement: fraction of its spikes)"),
    html_table(cost_rows, caption=f"Budgets per tick (Cortex-M3: instructions, goal {budget['cortex_m3_instructions']}; "
               f"AVR: cycles, goal {budget['avr_fraction']:.0%} of {budget['avr_cycles']}) and sizes"),
    comparison_table(thesis_rows, caption="Thesis (21 ms per 20 ms tick) and the soft-float model of why it missed"),
    figure(smk.output.figure, "C core (fixed point) vs Python float64 joint commands, difference on the right axis"),
    *(paragraph(n) for n in notes or ["Every format was built for every target."]),
)
