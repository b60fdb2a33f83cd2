"""The Canonical stage's report section (filter design, the 1.5 Hz networks, the Canonical application; thesis 13,
16.3). `section_parts` turns the outputs of canonical_filter_design, canonical_networks and canonical_application
(their JSON summaries and directories) into the section's HTML parts; `write` is the section rule's body.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Callable, Mapping

from cpg.reporting import comparison_table, figure, html_table, paragraph, write_section, yes


def section_parts(filt: Mapping, nets: Mapping, app: Mapping, config: Mapping, inp: Any) -> list[str]:
    """The section's parts from filter_design.json, networks_1p5hz.json, application.json, the whole config and the
    rule's inputs (`inp.network_dir`, `inp.application_dir`, `inp.filter_figure`, ... as the rule names them)."""
    net_dir = Path(inp.network_dir)
    cfg = config["canonical"]
    # Filter design (Figures 30-34)
    labels = list(filt["variants"])
    plain, adaptive = (filt["variants"][k]["servo_tick"] for k in labels)
    demo_plain, demo_adaptive = (filt["variants"][k]["filter"] for k in labels)  # the filters filter_design ran
    demo_tick_ms = 1000 * filt["servo_tick_s"]
    demo = cfg["filter_demo"]
    filter_rows = [
        {"quantity": "fc1 read off the PSD", "thesis": 15, "ours": filt["suggested_fc1_hz"], "unit": "Hz",
         "note": f"frequency below which {100 * demo['psd_fraction']:g} % of the 0-{demo['psd_band_max_hz']:g} Hz power lies"},
        {"quantity": f"extra reversals per period, {labels[0]}", "thesis": "ripple", "ours": plain["extra_reversals_per_period"],
         "unit": "1/period", "match": yes(plain["extra_reversals_per_period"] > 0)},
        {"quantity": f"ripple amplitude, {labels[0]}", "thesis": "visible", "ours": plain["amplitude_deg"], "unit": "deg"},
        {"quantity": f"extra reversals per period, {labels[1]}", "thesis": 0, "ours": adaptive["extra_reversals_per_period"],
         "unit": "1/period", "match": yes(adaptive["extra_reversals_per_period"] == 0),
         "note": f"{demo_tick_ms:g} ms servo samples; the reconstruction of Figure 29 reduces but need not remove the ripple"},
        {"quantity": f"ripple amplitude, {labels[1]}", "thesis": "none", "ours": adaptive["amplitude_deg"], "unit": "deg",
         "match": yes(adaptive["amplitude_deg"] < plain["amplitude_deg"])},
    ]


    def check_rows(name, result, expect_peaks):
        rows = []
        for leg, c in result["checks"].items():
            rows.append({
                "network": name, "leg": leg, "f measured (Hz)": result["frequency_hz"],
                "hip range (deg)": f"{c['hip_min_deg']:.1f} .. {c['hip_max_deg']:.1f}",
                "knee range (deg)": f"{c['knee_min_deg']:.1f} .. {c['knee_max_deg']:.1f}",
                "knee lag (deg)": c["knee_lag_deg"], "lag ~90": yes(abs(c["knee_lag_deg"] - 90) <= 20),
                "knee mid-stance": c["knee_at_midstance_deg"], "straight": yes(c["knee_at_midstance_deg"] > 165),
                "knee mid-swing": c["knee_at_midswing_deg"], "bent": yes(c["knee_at_midswing_deg"] < 140),
                "flexion peaks/period": c["knee_flexion_peaks_per_period"],
                "peaks as thesis": yes(abs(c["knee_flexion_peaks_per_period"] - expect_peaks) < 0.01),
            })
        return rows


    net_rows, phase_rows, range_rows, net_parts = [], [], [], []
    for name, result in nets.items():
        net_rows += check_rows(name, result, 2 if "double_bump" in name else 1)
        for neuron, p in result["phases"].items():
            err = abs((p["measured_deg"] - p["expected_deg"] + 180) % 360 - 180)
            phase_rows.append({"network": name, "neuron": neuron, "after": p["leader"], "designed (deg)": p["expected_deg"],
                               "measured (deg)": p["measured_deg"], "within tolerance": yes(err <= (5 if p["expected_deg"] == 0 else 15))})
        c = result["coupling"]
        range_rows.append({"network": name, "max |w|": c["max_abs_weight"], "int32 headroom (x)": c["int32_headroom"],
                           "int16 levels of smallest |w|": c["int16_levels_of_smallest"],
                           "int16 rel. error of smallest": c["int16_rel_error_of_smallest"]})
        net_parts.append(figure(net_dir / f"fig_{name}.png", f"{name}: spikes and joint angles at 1.5 Hz"))
        net_parts.append(figure(net_dir / f"wiring_{name}.png", f"{name}: generated wiring diagram"))
        net_parts.append(figure(net_dir / f"walk_{name}.gif", f"{name}: one period, treadmill view", width="320px"))

    mode = app["filters"]
    app_rows, cause_rows, filter_rows_app, app_thesis_rows = [], [], [], []
    for f, entry in app["frequencies"].items():
        result = entry["by_filters"][mode]
        app_rows += check_rows(f"Canonical {f} Hz", result, 1)
        app_rows[-1]["target f (Hz)"] = app_rows[-2]["target f (Hz)"] = float(f)
        d = entry["diagnostics"]
        cause_rows.append({
            "f (Hz)": float(f), "knee onset after CPG1 (deg)": d["knee_onset_lag_deg"],
            "hip burst (periods)": d["hip_burst"]["length_periods"], "knee burst (periods)": d["knee_burst"]["length_periods"],
            "knee spikes/burst": d["knee_burst"]["spikes_per_burst"],
            "summed-signal knee lag (deg)": d["summed_signal_knee_lag_deg"],
            "filter lag target (deg)": entry["target_lag_deg"]["left_knee"]})
        for label in ("table15", "tuned"):
            r = entry["by_filters"][label]
            c, kf, hf = r["checks"]["left"], r["filters"]["left_knee"], r["filters"]["left_hip"]
            filter_rows_app.append({
                "f (Hz)": float(f), "filters": label,
                "hip fc2/A/B": f"{hf['fc2']:g} / {hf['A']:g} / {hf['B']:g}",
                "knee fc2/A/B": f"{kf['fc2']:g} / {kf['A']:g} / {kf['B']:g}",
                "knee filter lag (deg)": kf["lag_deg"], "knee extra reversals/period": kf["extra_reversals_per_period"],
                "knee lag (deg)": c["knee_lag_deg"], "lag ~90": yes(abs(c["knee_lag_deg"] - 90) <= 20),
                "stance knee": c["knee_at_midstance_deg"], "straight": yes(c["knee_at_midstance_deg"] > 165),
                "swing knee": c["knee_at_midswing_deg"], "bent": yes(c["knee_at_midswing_deg"] < 140)})
        lags = {label: entry["by_filters"][label]["checks"]["left"]["knee_lag_deg"] for label in ("table15", "tuned")}
        app_thesis_rows.append({"quantity": f"knee lags hip at {f} Hz", "thesis": "about 90",
                                "ours": f"table15 {lags['table15']:.1f}, tuned {lags['tuned']:.1f}", "unit": "deg",
                                "match": yes(abs(lags[mode] - 90) <= 20), "note": f"{mode} filters are used"})

    thesis_rows = [
        {"quantity": "Canonical knee lags hip", "thesis": "about 90", "ours": nets["canonical"]["checks"]["left"]["knee_lag_deg"], "unit": "deg"},
        {"quantity": "Double Bump knee flexion peaks per period", "thesis": 2,
         "ours": nets["double_bump"]["checks"]["left"]["knee_flexion_peaks_per_period"], "unit": ""},
        {"quantity": "Canonical largest |weight| (I270)", "thesis": 5e8, "ours": nets["canonical"]["coupling"]["max_abs_weight"], "unit": ""},
        {"quantity": "Canonical 2 largest |weight| (I180+)", "thesis": 157181, "ours": nets["canonical2"]["coupling"]["max_abs_weight"], "unit": ""},
    ]
    spikes_lo, spikes_hi = (f(r["knee spikes/burst"] for r in cause_rows) for f in (min, max))
    raw_lo, raw_hi = (f(r["summed-signal knee lag (deg)"] for r in cause_rows) for f in (min, max))
    table15_rows = [r for r in filter_rows_app if r["filters"] == "table15"]
    rippling = ", ".join(f"{r['f (Hz)']:g}" for r in table15_rows if r["knee extra reversals/period"] > 0)
    lag_off = ", ".join(f"{r['f (Hz)']:g}" for r in table15_rows if r["lag ~90"] == "no")
    nf = cfg["network_filter"]  # the filter networks_1p5hz gave every 1.5 Hz network
    return [
        "<h3>Filter design (Figures 30-34)</h3>",
        paragraph("The table07 1.5 Hz half-centre's difference signal CPG1 - CPG2 "
                  f"({filt['integrator']} RK4; its own period {filt['period_s']:.3f} s), its power spectrum, and the hip "
                  f"angle after the two-stage low-pass (fc1 {demo_plain['fc1']:g} Hz, fc2 {demo_plain['fc2']:g} Hz) without "
                  f"and with the interval-adaptive terms A = {demo_adaptive['A']:g}, B = {demo_adaptive['B']:g} (our "
                  f"reconstruction of Figure 29, docs/networks.md). Ripple is counted on the {demo_tick_ms:g} ms "
                  "servo samples: direction reversals beyond the two turning points of each period."),
        figure(Path(inp.filter_figure), "Difference signal, PSD, filtered angle without and with A, B"),
        comparison_table(filter_rows, "Filter: thesis vs this project"),
        "<h3>Networks at 1.5 Hz (tables 08 and 09; Figures 36, 38, 41)</h3>",
        paragraph(f"Wiring derived from the stated phase relations (docs/networks.md). Checks over {cfg['check_periods']} "
                  f"steady-state periods after {cfg['settle_periods']} settling periods; filter fc1 {nf['fc1']:g} Hz, "
                  f"fc2 {nf['fc2']:g} Hz, A {nf['A']:g}, B {nf['B']:g} for every network."),
        comparison_table(thesis_rows, "1.5 Hz networks: thesis vs this project"),
        html_table(net_rows, caption="Gait checks per network and leg"),
        html_table(phase_rows, caption="Burst-onset phases (tolerance 5 deg for antiphase links, 15 deg for the 90 deg knee delay)"),
        html_table(range_rows, caption="Largest coupling magnitude vs the 32-bit range and 16-bit scaling"),
        *net_parts,
        "<h3>Canonical application (16.3, Figures 71-76)</h3>",
        paragraph(f"Stage-1 oscillators and stage-2 p = {float(cfg['phase_deg']):g} deg neurons (source: {app['source']}) in the Canonical "
                  f"network; both legs, the right one 180 deg from the left. {cfg['output_periods']} periods at the "
                  f"{1000 * float(config['controller']['servo_tick_s']):g} ms servo tick are in "
                  f"results/canonical/<f>hz.csv, written with the {mode} filters (config canonical.filters)."),
        paragraph("Why table15 does not fit these neurons: the knee extensor is held down by CPG2 and can only fire "
                  "between its release (~90 deg) and CPG2's next burst (180 deg), and the stage-2 neurons fire short "
                  f"bursts ({spikes_lo:.0f}-{spikes_hi:.0f} spikes). So the summed knee signal's fundamental lags the "
                  f"hip's by only {raw_lo:.0f}-{raw_hi:.0f} deg although the knee bursts start ~90 deg after the hip's; "
                  "the rest of the 90 deg must come "
                  "from the filter, whose adaptive first stage delays sparse spikes more (RC1 grows with the spike "
                  "interval). table15's knee filters were tuned by hand for the thesis' spike trains; on these the knee "
                  f"ripples at {rippling or 'no'} Hz and its lag is off 90 by more than 20 deg at {lag_off or 'no'} Hz. "
                  "The tuned filters (cpg.protocols.filter_tuning) keep fc1 = 15 Hz "
                  "and pick fc2, A, B from a grid: no spurious servo reversal, and every joint lagging its command "
                  "wave (+1 from an extensor/flexor burst onset to the next opposing onset) by the same amount as the "
                  "hip does with table15's hip filter. The knee lag is then the network's own onset delay; it is a "
                  "design target of the tuning, not an independent test (the stance/swing checks are)."),
        comparison_table(app_thesis_rows, "Canonical application: thesis vs this project"),
        html_table(cause_rows, caption="Spike-level causes (left leg): onset delay, burst lengths, lag of the summed signals"),
        html_table(filter_rows_app, caption="table15 vs tuned filters on the same spikes (left leg)"),
        figure(Path(inp.comparison_figure), "Left hip and knee with table15 (solid) and tuned (dashed) filters"),
        figure(Path(inp.application_figure), f"Hip and knee of both legs at each frequency ({mode} filters)"),
        html_table(app_rows, caption=f"Gait checks per frequency and leg ({mode} filters)"),
        *[figure(Path(inp.application_dir) / f"walk_{f}hz.gif", f"Canonical at {f} Hz, one period", width="320px")
          for f in app["frequencies"]],
    ]


def write(inp: Mapping[str, Any], out: Mapping[str, Any], config: Mapping[str, Any], log: Callable[[str], None]) -> None:
    """Write `out["section"]` from the rule's inputs `inp` (filter_design, networks, application and their figures)."""
    filt, nets, app = (json.loads(Path(p).read_text()) for p in (inp["filter_design"], inp["networks"], inp["application"]))
    write_section(out["section"], "canonical", "From spikes to joint angles: filter, walking networks, Canonical application",
                  *section_parts(filt, nets, app, config, inp))
    log(f"wrote {out['section']}")
