# Physics preset: the full disturbance sweep and longer sensitivity runs (docs/physics.md).
#   snakemake --cores 2 --configfile config/presets/physics_full.yaml physics
# Merged over config/config.yaml (Snakemake's --configfile); every other setting stays as there.
# The default config runs the push ladder (0.02-0.64 N s doubling, both ways) in the first stride
# after 1 s; this one runs a finer ladder to the same cap (0.64 N s: a hand's 2 m/s on the 0.28 kg
# the hips carry, docs/physics.md), forward and backward, in a seeded one of 3 strides, and more
# slopes, frictions and loads. With the pitch locked no gait falls below the cap (docs/physics.md).
physics:
  disturbance:
    push_strides: 3
    push_n_s: [0.01, 0.02, 0.03, 0.05, 0.1, 0.2, 0.32, 0.5, 0.64, -0.01, -0.02, -0.03, -0.05, -0.1, -0.2, -0.32, -0.5, -0.64]
    slopes_deg: [5.0, 2.5, -2.5, -5.0]
    frictions: [0.3, 0.4, 0.6, 0.8, 1.0]
    payload_fractions: [0.25, 0.5, 0.75, 1.0]
  sensitivity:
    duration_s: 14.0
