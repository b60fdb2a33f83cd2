"""The half-centre stage's report section (thesis chapters 8-10 against this project's runs). `section_parts` turns
the outputs of half_centre_runs (runs.json) and half_centre_nsga2 (nsga2.json) into the section's HTML parts: the
thesis-vs-ours table, the integrator table, the NSGA-II description and the figures; `write` is the rule's body.
"""

from __future__ import annotations

import json
from typing import Any, Callable, Mapping

from cpg import reporting as rp
from cpg.model.network import DEFAULT_H
from cpg.reporting import yes

#: the thesis' best NSGA-II solution (section 9.3: trial 3, solution 17) and its spike counts n1 / n2
THESIS_BEST_COUNTS = (13, 4)


def close(ours: float, thesis: float, rel: float = 0.02) -> str:
    """"yes" within `rel` of the thesis' value."""
    return yes(abs(ours - thesis) <= rel * abs(thesis))


def section_parts(runs: Mapping, search: Mapping, cfg: Mapping, fig: Any) -> list[str]:
    """The section's HTML parts from runs.json, nsga2.json, the config's half_centre section and the figure paths
    (`fig.fig_rk4`, `fig.fig_single`, ... as the rule names its inputs)."""
    main, *others = runs["integrators"]
    thesis_ifa = runs["thesis_ifa"]  # the thesis' plain-IFA numbers (half_centre_runs.py, Table 6)

    def just_below_half(hz):
        top = thesis_ifa["start_below_hz"]
        return yes(0.9 * top <= hz < top)

    def also(block, key, fmt="{:.4g}"):
        """The other integrators' value of the same quantity, for the note column."""
        parts = [f"{name}: {fmt.format(block(name)[key])}" for name in others]
        return ("; ".join(parts)) if parts else ""

    t4 = lambda model: lambda integ: runs["table04"][f"{model}/{integ}"]  # noqa: E731
    ifa, ifa2 = t4("IFA"), t4("IFA2")
    t7 = lambda integ: runs["table07"][integ]  # noqa: E731
    sn = runs["single_neuron"]
    ton, sfa = sn["tonic_spiking"], sn["spike_frequency_adaptation"]
    nsga = cfg["nsga2"]
    targets, ends = nsga["targets"], nsga["window_ends_s"]
    target_text = f"{targets[0]} / {targets[1]}"
    thesis_best_objective = sum((t - n) ** 2 for t, n in zip(targets, THESIS_BEST_COUNTS))
    best = search["best"]
    ifa2_periods = ifa2(main)["period_steps"]
    variants = runs["table04_ginc_variants"]
    variant_text = "; ".join(f"ginc {float(g):g}: {v['steady_hz']:.3f} Hz from {v['steady_from_s']:.2f} s" for g, v in variants.items())

    rows = [
        {"quantity": "RK4, dx/dt = x: x(1) against e", "thesis": "closely approximates (Figure 13)",
         "ours": f"x(1) = {runs['rk4']['x_end']:.12f}, e = {runs['rk4']['exact_end']:.12f}", "match": yes(runs["rk4"]["max_rel_error"] < 1e-6),
         "note": f"max relative error {runs['rk4']['max_rel_error']:.2g} on [0, 1]"},
        {"quantity": f"single neuron, table11 as printed (a = {ton['printed_a_on']:g}): spikes", "thesis": "fires (Figures 14-15)",
         "ours": ton["spikes_with_printed_a_on"], "match": yes(ton["spikes_with_printed_a_on"] > 0),
         "note": f"a/b = {ton['printed_a_on'] / ton['b']:g} never reaches vthresh {ton['vthresh']:g}; we use a = {ton['a_on']:g}"},
        {"quantity": f"tonic spiking (a = {ton['a_on']:g}): inter-spike interval first / last", "thesis": "constant (Figure 14)",
         "ours": f"{ton['first_isi_s']:.3f} / {ton['last_isi_s']:.3f}", "unit": "s",
         "match": yes(abs(ton["first_isi_s"] - ton["last_isi_s"]) < 1e-9)},
        {"quantity": f"adaptation (a = {sfa['a_on']:g}): inter-spike interval first / last", "thesis": "grows (Figure 15)",
         "ours": f"{sfa['first_isi_s']:.3f} / {sfa['last_isi_s']:.3f}", "unit": "s",
         "match": yes(sfa["last_isi_s"] > 2 * sfa["first_isi_s"])},
        {"quantity": "adaptation: peak g (K concentration)", "thesis": "within the 0 .. 0.2 axis of Figure 15",
         "ours": sfa["g_max"], "match": yes(sfa["g_max"] <= 0.2)},
        {"quantity": "table04 IFA: frequency of the first cycle", "thesis": f"just below {thesis_ifa['start_below_hz']:g}",
         "ours": ifa(main)["first_hz"],
         "unit": "Hz", "match": just_below_half(ifa(main)["first_hz"]), "note": also(ifa, "first_hz")},
        {"quantity": "table04 IFA: steady frequency", "thesis": thesis_ifa["steady_hz"], "ours": ifa(main)["steady_hz"], "unit": "Hz",
         "match": close(ifa(main)["steady_hz"], thesis_ifa["steady_hz"]),
         "note": "; ".join(filter(None, [also(ifa, "steady_hz"), "printed ginc 0.015 has 2 digits; " + variant_text]))},
        {"quantity": f"table04 IFA: time to steady state (within {100 * cfg['table04']['steady_tolerance']:g} %)",
         "thesis": thesis_ifa["steady_from_s"], "ours": ifa(main)["steady_from_s"], "unit": "s",
         "match": close(ifa(main)["steady_from_s"], thesis_ifa["steady_from_s"], 0.1), "note": also(ifa, "steady_from_s", "{:.3f}")},
        {"quantity": "table04 IFA: lowest membrane potential", "thesis": "about -4.5 (axis of Figure 18)",
         "ours": ifa(main)["v_min"], "match": yes(-4.5 <= ifa(main)["v_min"] <= -4.0),
         "note": "one inhibitory kick is I*h = -4; the figure's axis floor -4.5 is MATLAB's next 0.5 tick"},
        {"quantity": "table04 IFA2: frequency of the first cycle", "thesis": f"just below {thesis_ifa['start_below_hz']:g}",
         "ours": ifa2(main)["first_hz"],
         "unit": "Hz", "match": just_below_half(ifa2(main)["first_hz"]), "note": also(ifa2, "first_hz")},
        {"quantity": f"table04 IFA2: cycle periods over {cfg['table04']['duration_s']:g} s", "thesis": "unchanged", "unit": f"steps of {DEFAULT_H * 1000:g} ms",
         "ours": ", ".join(map(str, ifa2_periods)), "match": yes(len(set(ifa2_periods)) == 1)},
        {"quantity": "table04 IFA2: lowest membrane potential", "thesis": "about -4.5 (Figure 21)", "ours": ifa2(main)["v_min"],
         "match": yes(-4.5 <= ifa2(main)["v_min"] <= -4.0)},
        {"quantity": f"NSGA-II: solutions that fire exactly {target_text}", "thesis": "none in 4 repeats",
         "ours": " / ".join(str(n) for n in search["exact_hits_per_repeat"]),
         "note": f"per repeat (final population of {nsga['population']})"},
        {"quantity": "NSGA-II: best solution, spikes n1 / n2",
         "thesis": f"{THESIS_BEST_COUNTS[0]} / {THESIS_BEST_COUNTS[1]} (trial 3, solution 17)",
         "ours": f"{best['n1']} / {best['n2']} (repeat {best['repeat']}, solution {best['solution']})",
         "match": yes(best["f1_plus_f2"] <= thesis_best_objective),
         "verdict": "beaten" if best["f1_plus_f2"] < thesis_best_objective else "",
         "note": f"ours at least as close to {target_text} as the thesis' best"},
        {"quantity": "table07 single neuron: spikes n1 / n2", "thesis": "16 / 1",
         "ours": f"{search['table07_single_neuron']['n1']} / {search['table07_single_neuron']['n2']}",
         "match": yes(search["table07_single_neuron"]["n1"] == 16 and search["table07_single_neuron"]["n2"] == 1),
         "note": f"inside the half-centre CPG1 fires {t7(main)['cpg1_spikes_per_burst'][0]} spikes per burst"},
        {"quantity": "table07 half-centre (I = -127181): frequency", "thesis": 1.5, "ours": t7(main)["steady_hz"], "unit": "Hz",
         "match": close(t7(main)["steady_hz"], 1.5), "note": also(t7, "steady_hz")},
    ]

    integrator_table = [
        {"run": f"table04 {m}", "integrator": integ, "cycle frequencies (Hz)": ", ".join(f"{f:.4f}" for f in runs["table04"][f"{m}/{integ}"]["frequency_hz"]),
         "steady from (s)": runs["table04"][f"{m}/{integ}"]["steady_from_s"]}
        for m in ("IFA", "IFA2") for integ in runs["integrators"]
    ] + [
        {"run": "table07", "integrator": integ, "cycle frequencies (Hz)": ", ".join(f"{f:.4f}" for f in t7(integ)["frequency_hz"]),
         "steady from (s)": t7(integ)["steady_from_s"]}
        for integ in runs["integrators"]
    ]
    best_rows = [{"repeat": r["repeat"], "seed": r["seed"], "best solution": r["solution"], "n1": r["n1"], "n2": r["n2"]}
                 for r in search["best_per_repeat"]]
    genes = best["genes"]
    sn_cfg = cfg["single_neuron"]

    return [
        rp.paragraph(
            f"All runs use h = {DEFAULT_H:g} s, the thesis' neuron-by-neuron update order, and the {main} RK4 integrator "
            f"(the thesis' Figure 11) for the figures; the table also lists {', '.join(others) or 'no other integrator'}. "
            "Recordings (MCAP and rerun .rrd) of every run are in results/half_centre/recordings/."
        ),
        rp.comparison_table(rows),
        rp.figure(fig.fig_rk4, "RK4 check (Figure 13): dx/dt = x against exp(t)."),
        rp.paragraph(
            f"Single neuron (Figures 14-15): table11 prints a tonic input of {ton['printed_a_on']:g} with b = {ton['b']:g}, so v "
            f"settles at a/b = {ton['printed_a_on'] / ton['b']:g} and never reaches vthresh {ton['vthresh']:g}; firing needs "
            f"a > vthresh * b = {ton['vthresh'] * ton['b']:g}. We use a = {sn_cfg['a_on']:g} "
            f"from {sn_cfg['t_on_s']:g} s to {sn_cfg['t_off_s']:g} s (config half_centre.single_neuron.a_on): the adapting "
            f"neuron's peak g, {sfa['g_max']:.3f}, {'stays within' if sfa['g_max'] <= 0.2 else 'leaves'} Figure 15's 0 .. 0.2 "
            "axis (the shipped a = 24 is the largest integer input that stays within it; Figure 14's input axis reaches 30)."
        ),
        rp.figure(fig.fig_single, "Tonic spiking and spike-frequency adaptation (Figures 14-15)."),
        rp.figure(fig.fig_ifa, "table04 half-centre with plain IFA (Figures 18-20)."),
        rp.figure(fig.fig_ifa2, "table04 half-centre with IFA2, t_reset 0.3 s (Figures 21-23)."),
        rp.figure(fig.fig_frequency, "Frequency of each complete cycle (CPG1 burst onset to the next); dotted: start of the steady run."),
        rp.html_table(integrator_table, caption="Cycle frequencies per integrator"),
        rp.paragraph(
            f"Spike-count search (section 9.3): pymoo NSGA-II, population {nsga['population']}, {nsga['generations']} generations, "
            f"seeds {', '.join(map(str, nsga['seeds']))}; genes a, ginc, d, tau within table05 (tau floored at {nsga['tau_floor']:g} s, "
            f"because tau = 0 cannot be simulated); vthresh {nsga['fixed']['vthresh']:g}, c {nsga['fixed']['c']:g}, b {nsga['fixed']['b']:g}, "
            f"t_reset {nsga['fixed']['t_reset']:g} s fixed. n1 counts spikes at steps {search['windows_steps'][0][0]}..{search['windows_steps'][0][1]} "
            f"(t <= {ends[0]:g} s), n2 at steps {search['windows_steps'][1][0]}..{search['windows_steps'][1][1]} "
            f"({ends[0]:g} s < t <= {ends[1]:g} s); targets n1 = {targets[0]}, n2 = {targets[1]}. Best solution: "
            + ", ".join(f"{k} = {v:.5g}" for k, v in genes.items()) + "."
        ),
        rp.figure(fig.fig_counts, f"Spike counts of the {nsga['population']} final solutions of each repeat (Figures 24-27)."),
        rp.figure(fig.fig_convergence, f"Best ({targets[0]}-n1)^2 + ({targets[1]}-n2)^2 per generation."),
        rp.html_table(best_rows, caption="Best solution of each repeat"),
        rp.figure(fig.fig_1p5hz, "table07 half-centre at about 1.5 Hz (Figure 28)."),
        rp.paragraph(
            f"table07 half-centre: CPG1 fires {t7(main)['cpg1_spikes_per_burst'][0]} spikes per burst at "
            f"{t7(main)['steady_hz']:.4f} Hz (thesis: 16 spikes, 1.5 Hz)."
        ),
    ]


def write(inp: Mapping[str, Any], out: Mapping[str, Any], config: Mapping[str, Any], log: Callable[[str], None]) -> None:
    """Write `out["section"]` from the rule's inputs `inp` (runs, search and the figures) and the pipeline config."""
    with open(inp["runs"]) as fh:
        runs = json.load(fh)
    with open(inp["search"]) as fh:
        search = json.load(fh)
    rp.write_section(out["section"], "half_centre", "Half-centre oscillators (thesis chapters 8-10)",
                     *section_parts(runs, search, config["half_centre"], inp))
    log("section written")
