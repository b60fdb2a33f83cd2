# Closed-loop preset: a larger GA and a fuller robustness sweep (docs/closed_loop.md), for the cluster profile:
#   snakemake closed_loop --profile profiles/slurm --configfile config/presets/closed_loop_full.yaml
# Merged over config/config.yaml (Snakemake's --configfile); every other setting stays as there.
# The default evolves 4 generations of 10 on 3 scenarios + the nominal a generation (a few minutes on 2 cores);
# this one 20 generations of 40 on 8, with the push ladder both ways up to 4 N s and more slopes and loads.
closed_loop:
  nthread: 2
  max_generations: 20
  sample: 8
  ga: {population: 40, init_spread: 1.5, truncation: 0.2, sigma_initial: 0.3, sigma_min: 0.01, sigma_max: 1.0, sigma_spread: 3.0}
  scenarios:
    push_strides: 3
    push_n_s: [0.25, 0.5, 1.0, -0.25, -0.5, -1.0]
    slopes_deg: [5.0, 2.5, -2.5, -5.0]
    frictions: [0.3, 0.6, 1.0]
    payload_fractions: [0.25, 0.5, 1.0, 1.5]
  robustness:
    bases: [human_combined, canonical_1hz]
    trials: 20
    push_n_s: [0.1, 0.25, 0.5, 1.0, 2.0, 4.0, -0.1, -0.25, -0.5, -1.0, -2.0, -4.0]
    slopes_deg: [5.0, 2.5, -2.5, -5.0]
    frictions: [0.3, 0.4, 0.6, 0.8, 1.0]
    payload_fractions: [0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0]
  prc: {phases: 16}
