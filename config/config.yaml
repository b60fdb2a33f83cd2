# The one configuration of the pipeline, validated against workflow/schemas/config.schema.yaml.
# Every seed, target, threshold and filter setting the stages use lives here.

# Master seed; stages derive their own streams from it unless they set their own.
seed: 2006

recording:
  # simulated periods recorded per network (MCAP + rerun .rrd)
  periods: 3

report:
  # order of the report's sections (each a stage's results/<stage>/section.html)
  sections: [gait, half_centre, stage1, stage2, canonical, human]

gait:
  # raw joint-angle time series (60 Hz) and its foot-strike events (data/gait/README.md)
  series: data/gait/subject01_walk1_timeseries.csv
  events: data/gait/subject01_walk1_events.csv
  # the cycle runs from a foot strike of this leg to its next one (the thesis used the left leg)
  reference_leg: left
  # RedBot hip angle: hip_flexion (pelvis-relative, GaitLab HIP FLEXEXT analogue) or thigh_from_vertical
  hip_angle: hip_flexion
  # uniform samples of the stored cycle: phase k/N, k = 0 .. N-1
  samples_per_cycle: 100

half_centre:
  # integrators to run the half-centres with (SPEC 2); the first is the one the figures show
  integrators: [split, joint]
  rk4:                      # thesis 7.2: dx/dt = x, x(0) = 1 against e^t
    t_end_s: 1.0
    h: 0.002
  single_neuron:            # thesis 7.3, Figures 14-15: tonic input 0 -> a_on -> 0
    table: data/thesis/table11_single_neuron_demo.csv
    # table11 prints a_on = 10, which cannot fire (a/b = 0.2 < vthresh 0.4; firing needs a > 20).
    # 24 is the largest integer input whose adaptation g stays within Figure 15's 0 .. 0.2 axis
    # (Figure 14's input axis reaches 30); docs/half_centre.md
    a_on: 24
    t_on_s: 0.5
    t_off_s: 2.5
    duration_s: 3.0
  table04:                  # thesis 9.1-9.2, 10.1-10.2, Figures 18-23
    table: data/thesis/table04_ifa2_test.csv
    duration_s: 10.0
    # a cycle counts as steady when its frequency is within this fraction of the last cycle's
    steady_tolerance: 0.01
    # ginc is printed to 2 significant digits: rerun plain IFA at the ends of its rounding interval
    ginc_variants: [0.0145, 0.0155]
  nsga2:                    # thesis 9.3, 10.3, Figures 24-27
    bounds: data/thesis/table05_nsga2_bounds.csv
    fixed: {vthresh: 0.4, c: 0.0, b: 50.0, t_reset: 0.2}
    # table05's tau minimum 0 cannot be simulated (dg/dt = -g/tau): floor it here (s)
    tau_floor: 0.001
    targets: [15, 5]
    window_ends_s: [0.168, 0.334]
    population: 20
    generations: 10
    seeds: [1, 2, 3, 4]
  table07:                  # thesis 10.3, Figure 28: the 1.5 Hz half-centre
    table: data/thesis/table07_hco_1p5hz.csv
    duration_s: 4.0
    figure_s: 1.0

stage1: {}

stage2: {}

canonical: {}

human: {}
