# Physics preset: the full disturbance sweep and longer sensitivity runs (docs/physics.md).
#   snakemake --cores 2 --configfile config/presets/physics_full.yaml physics
# Merged over config/config.yaml (Snakemake's --configfile); every other setting stays as there.
# The default config runs 3 push magnitudes in the first stride after 1 s (about 45 s of CPU for
# every gait and both readings); this one sweeps the pushes, forward and backward, up to where
# every open-loop gait falls, in a seeded one of 3 strides, and more slopes, frictions and loads.
physics:
  disturbance:
    push_strides: 3
    push_n_s: [0.01, 0.02, 0.03, 0.05, 0.1, 0.2, 0.5, -0.01, -0.02, -0.03, -0.05, -0.1, -0.2, -0.5]
    slopes_deg: [5.0, 2.5, -2.5, -5.0]
    frictions: [0.3, 0.4, 0.6, 0.8, 1.0]
    payload_fractions: [0.25, 0.5, 0.75, 1.0]
  sensitivity:
    duration_s: 14.0
