# The one configuration of the pipeline, validated against workflow/schemas/config.schema.yaml.
# Every seed, target, threshold and filter setting the stages use lives here.

# Master seed; stages derive their own streams from it unless they set their own.
seed: 2006

recording:
  # simulated periods recorded per network (MCAP + rerun .rrd)
  periods: 3

report:
  # order of the report's sections (each a stage's results/<stage>/section.html)
  sections: [gait, half_centre, stage1, stage2, canonical, human, controller, physics, firmware, hardware]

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
    # a cycle counts as steady when its frequency is within this fraction of the last cycle's
    steady_tolerance: 0.01

stage1:
  # OSCILLATIONS sweep (SPEC 6): frequencies in order, behavioural memory from table10
  trial_solution: data/thesis/table10_stage1_trial_solution.csv
  thesis_table: data/thesis/table12_stage1_frequency.csv
  frequencies_hz: [0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5, 2.75, 3.0, 3.25, 3.5]
  # beyond the thesis: any other frequencies, each seeded by the nearest grid oscillator
  extra_frequencies_hz: [1.1]
  threshold_s2: 9.0e-6
  max_generations: 10
  h_s: 0.002
  integrator: split
  # statistics mode: repeat stages 1 and 2 with seeds 0 .. N-1, one Snakemake job per seed (0 = off)
  statistics_seeds: 10
  ga:  # breeder settings (docs/ga.md); population and init_spread are the thesis'
    population: 200
    init_spread: 5.0
    truncation: 0.1
    recombination_extension: 0.25
    sigma_initial: 0.1
    sigma_min: 0.001
    sigma_max: 2.0
    adapt_factor: 1.5
    target_success: 0.2
    sigma_spread: 5.0  # each child's sigma log-uniform in [sigma / 5, 5 sigma] (docs/ga.md: measured)
    elite_children: 0.2  # a fifth of the children mutate the elite alone (local polish)
  # bounds keep results physically realisable (thesis' advice): off reproduces the thesis
  use_bounds: false
  bounds:  # gene: [lower, upper]; weights fit a signed 32-bit integer, h*b stays RK4-stable
    vthresh: [1.0e-3, 1.0e+6]
    a: [0.0, 1.0e+9]
    b: [0.0, 1000.0]
    ginc: [0.0, 1000.0]
    d: [-1.0e+9, 0.0]
    tau: [0.002, 1.0e+6]
    I12: [-2147483648.0, 0.0]

stage2:
  # PHASES sweeps (SPEC 6); each: targets = frequencies x phases in order, first trial =
  # the stage-1 oscillator of the first frequency, then the previous target's best.
  # frequencies_hz "stage1" = the stage-1 grid; I23 is multiplied by i23_scale inside PHASES;
  # thesis_grid: counted in the thesis-vs-ours comparison.
  thesis_tables:
    phase: data/thesis/table13_stage2_phase.csv
    phase_i23x1000: data/thesis/table14_stage2_phase_I23x1000.csv
  sweeps:
    phase90_vs_frequency: {frequencies_hz: stage1, phases_deg: [90], i23_scale: 1, thesis_grid: true}
    phase45_vs_frequency: {frequencies_hz: stage1, phases_deg: [45], i23_scale: 1, thesis_grid: true}
    phases_at_1hz: {frequencies_hz: [1.0], phases_deg: [15, 30, 45, 60, 75, 90], i23_scale: 1, thesis_grid: true}
    phases_at_2hz: {frequencies_hz: [2.0], phases_deg: [15, 30, 45, 60, 75, 90], i23_scale: 1, thesis_grid: true}
    phase90_vs_frequency_i23x1000: {frequencies_hz: stage1, phases_deg: [90], i23_scale: 1000, thesis_grid: true}
    phase45_vs_frequency_i23x1000: {frequencies_hz: stage1, phases_deg: [45], i23_scale: 1000, thesis_grid: true}
    # beyond the thesis: any list of targets (frequencies off the grid need stage1.extra_frequencies_hz)
    custom_targets: {frequencies_hz: [1.1], phases_deg: [37], i23_scale: 1, thesis_grid: false}
  threshold_deg2: 1.0
  max_generations: 10
  ga:  # breeder settings (docs/ga.md); population and init_spread are the thesis'
    population: 200
    init_spread: 5.0
    truncation: 0.1
    recombination_extension: 0.25
    sigma_initial: 0.1
    sigma_min: 0.001
    sigma_max: 2.0
    adapt_factor: 1.5
    target_success: 0.2
    sigma_spread: 1.0  # off: stage 2 already meets its target and got worse with stage 1's mixture (docs/ga.md)
    elite_children: 0.0
  # bounds keep results physically realisable (thesis' advice): off reproduces the thesis
  use_bounds: false
  bounds:  # gene: [lower, upper]; weights fit a signed 32-bit integer, h*b stays RK4-stable
    vthresh: [1.0e-3, 1.0e+6]
    a: [0.0, 1.0e+9]
    b: [0.0, 1000.0]
    ginc: [0.0, 1000.0]
    d: [-1.0e+9, 0.0]
    tau: [0.002, 1.0e+6]
    I23: [-2147483648.0, 0.0]

canonical:
  # Spikes -> joint angles (SPEC 4, 5, 6 "Canonical application"); docs/networks.md.
  # stage-1/2 parameters of the application: "pipeline" (this project's GA results) or
  # "thesis" (printed tables 12/13; their slow rows do not reproduce their frequency)
  source: pipeline
  stage1_table: results/stage1/frequency_table.csv
  stage2_table: results/stage2/phase90_vs_frequency.csv
  # the stage-2 neurons used as knee neurons: the rows of stage2_table with this phase (deg behind CPG1)
  phase_deg: 90
  thesis_stage1_table: data/thesis/table12_stage1_frequency.csv
  thesis_stage2_table: data/thesis/table13_stage2_phase.csv
  # filters of the application: "table15" (the thesis' Appendix 4, tuned for ITS neurons) or
  # "tuned" (fc2, A, B re-tuned on our spikes: ripple-free, knee lagging its command wave like
  # the hip does with table15's hip filter; docs/networks.md). Both are measured and reported.
  filters: tuned
  filters_table: data/thesis/table15_canonical_filters.csv
  # candidates of the tuned filters (fc1 stays table15's 15 Hz)
  filter_tuning:
    fc2_hz: {min: 0.25, max: 10.0, step: 0.25}
    A: [0, 40, 80, 160, 320]
    B: [0, 8, 15]
  frequencies_hz: [0.5, 1.0, 1.5, 2.0, 2.5, 3.0]
  # periods skipped before the scaling window / written to <f>hz.csv / measured by the checks
  settle_periods: 2
  output_periods: 2
  check_periods: 4
  table07: data/thesis/table07_hco_1p5hz.csv
  table08: data/thesis/table08_canonical_1p5hz.csv
  table09: data/thesis/table09_network2_1p5hz.csv
  geometry: data/thesis/redbot_geometry.csv
  # filter of the 1.5 Hz network reproductions (the thesis' Double Bump filter, chapter 13)
  network_filter: {fc1: 15.0, fc2: 2.0, A: 140.0, B: 15.0}
  # Figures 30-34: the table07 half-centre's difference signal, filtered with and without A, B
  filter_demo:
    fc1: 15.0
    fc2: 1.0
    adaptive: {A: 140.0, B: 15.0}
    duration_s: 4.0
    settle_s: 1.0
    # suggest_fc1: fraction of the power below band_max_hz that fc1 must pass
    psd_fraction: 0.95
    psd_band_max_hz: 50.0
  gif_fps: 25

# One controller format for every backend (docs/controller.md): the servo tick, the joints'
# mechanical limits and how a controller starts. The knee's 120..180 deg is the RedBot's
# (SPEC 4); the hip's +-45 deg keeps the stance leg's hip at least 0.71 of the leg's length
# above the ground (the boom holds the hips). Limits widen to a design range that needs more.
controller:
  servo_tick_s: 0.02
  joint_limits_deg: {hip: [-45.0, 45.0], knee: [120.0, 180.0]}
  startup: warm            # warm: start from the state recorded after warm_start_periods; cold: from rest
  warm_start_periods: 2    # periods from rest before the start-up state is recorded (rounded up to a tick)
  precision_check_s: 60    # length of the float32 vs float64 comparison of every written controller
  startup_check_s: 10      # length of the cold-start vs warm-start comparison

human:
  # Human-like controller (SPEC 7): Figure 54 network evolved per joint, pruned, combined.
  # gait source: a cycle table in RedBot conventions (gait_ingest writes this one; any file
  # with columns phase,time_s,<leg>_<joint>_deg works), which leg, and the walking frequency
  cycle: results/gait/cycle.csv
  leg: left
  frequency_hz: 1.5
  # the fitness compares n = round(period / spacing) samples (1.5 Hz, 10 ms: the thesis' 67)
  sample_spacing_s: 0.01
  # half-centre: "table07" (the thesis' 1.5 Hz oscillator, only at 1.5 Hz) or "stage1"
  # (the stage-1 GA's oscillator for frequency_hz, from results/stage1/frequency_table.csv)
  hco: table07
  hco_table07: data/thesis/table07_hco_1p5hz.csv
  t_reset_s: 0.3
  stage1_table: results/stage1/frequency_table.csv
  initial_genes: data/thesis/table16_human_controller.csv
  initial_column: initial_hip_and_knee
  # the thesis' published results (MSE, survivors, shares) for the comparison tables
  thesis_results: data/thesis/human_controller_results.csv
  seed: 54
  # the thesis' protocol: GA stop, generations, pruning rule (Figure 55)
  threshold_deg2: 7.5
  max_generations: 20
  prune_fraction: 0.1
  accept_below_deg2: 14.0
  ga:  # breeder settings (docs/ga.md); unlike stages 1-2: truncation 0.2, sigma_initial 0.5
    population: 200
    init_spread: 5.0
    truncation: 0.2
    recombination_extension: 0.25
    sigma_initial: 0.5
    sigma_min: 0.001
    sigma_max: 2.0
    adapt_factor: 1.5
    target_success: 0.2
  # beyond the thesis: keep optimising the pruned network, with a neuron budget per joint
  # (at each network size: `restarts` GA runs of at most `max_generations`, each re-spreading a
  # population around the best so far; `ga` overrides human.ga while refining: a sigma floor of
  # 0.05 stops the mutation collapsing to 0.001 within ~30 generations, docs/human_controller.md)
  refine:
    enabled: true
    threshold_deg2: 5.0
    max_generations: 45
    restarts: 20
    ga: {sigma_min: 0.05}
    max_neurons: {hip: 3, knee: 4}
  # combined two-leg controller: simulated periods and the servo tick of its tables
  combined:
    periods: 4
  # statistics mode: the whole protocol once per seed, one Snakemake job per joint and seed
  statistics_seeds: [1, 2, 3, 4, 5, 6]

physics:
  # Does it walk? (issue 12, docs/physics.md): every gait through the thesis' glued-foot torque
  # analysis (SPEC 8) and a MuJoCo contact simulation of the RedBot built from these two tables.
  geometry: data/thesis/redbot_geometry.csv
  servos: data/thesis/table01_servos.csv
  supply_v: 6.0              # table01 column set: 4.8 or 6 V (the thesis ran the servos at 6 V)
  # gaits: the Canonical application at canonical.frequencies_hz and the combined human controller
  canonical: true
  human: true
  # controller: run each controller file tick by tick (results/canonical/application/<f>hz.yaml,
  # results/human/combined.yaml); csv: repeat the last period of its 20 ms table (<f>hz.csv, combined.csv)
  commands: controller
  duration_s: 10.0           # simulated per gait (the gait CSV's last period repeated)
  settle_s: 0.5              # not measured: the robot lands on its feet first
  fall_hip_height_m: 0.1     # a fall: the hips below half the leg length
  model:
    friction: 0.8            # feet and floor (MuJoCo's sliding friction)
    pitch: locked            # locked: the boom holds the hips' pitch; free: a hinge (it falls without a balance controller)
    timestep_s: 0.001
    integrator: implicitfast
    foot_radius_m: 0.01      # sphere feet inside the shin's end (a straight leg stays 200 mm long)
    kp_hip_nm_per_rad: 9.0   # servo position gain: the stall torque at ~5 deg of error
    kp_knee_nm_per_rad: 3.0
    kv_hip_nm_s_per_rad: 0.1
    kv_knee_nm_s_per_rad: 0.02
    armature_kg_m2: 1.0e-4   # reflected rotor inertia per servo; without it the straight stance leg chatters
    # contact softness: MuJoCo's default time constant, damping ratio 3 (1 made the feet bounce
    # 10-17 times per second at 1-3 Hz instead of landing once per step; docs/physics.md)
    contact_timeconst_s: 0.02
    contact_dampratio: 3.0
    slew_limit: true         # setpoints ramp at most at the servo's no-load speed (table01)
    hip_range_deg: [-90.0, 90.0]   # mechanical stops (without the knee's, a stance knee buckled to 210 deg)
    knee_range_deg: [60.0, 180.0]
  verdict:
    min_speed_fraction_of_ideal: 0.3
    max_slip_per_m: 0.3
    max_saturation_pct: 5.0
  video: {seconds: 2.0, fps: 10, playback: 0.5, width: 240, height: 180}
  friction_sweep: [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
  # beyond the thesis: the contact simulation as the GA objective for the Canonical readout
  # (hip scaling, knee scaling, knee lag; cpg/physics/search.py). Off by default: ~1 min per
  # frequency on 2 cores; docs/physics.md has the last run's numbers.
  search:
    enabled: false
    frequencies_hz: [1.0, 1.5]
    seed: 12
    duration_s: 6.0
    max_slip_per_m: 0.3
    max_saturation_pct: 5.0
    penalty_m_s: 1.0         # fitness = -speed + penalty * (fell + not walking + relative slip and saturation excess)
    max_generations: 5
    bounds:
      hip_amplitude: [0.5, 1.3]
      knee_flexion: [0.3, 1.2]
      knee_lag: [0.75, 1.25]
    ga: {population: 12, init_spread: 1.5, truncation: 0.3, sigma_initial: 0.1, sigma_min: 0.01, sigma_max: 0.5}

firmware:
  # Firmware export (issue 10, docs/firmware.md): every controller the pipeline writes as C,
  # built, checked against the Python float64 backend and budgeted in emulation.
  controllers: {human: true, canonical: true}   # results/human/combined.yaml, results/canonical/application/<f>hz.yaml
  formats: [fixed, float32, float64]
  targets: [host, cortex-m3, avr]             # a target whose tools are missing is reported as not built
  range_run_s: 60            # simulated run the fixed-point scales are chosen from
  headroom: 4.0              # largest simulated magnitude x headroom must fit int32
  min_v_resolution: 1.0e-3   # v's fixed-point step at most this fraction of vthresh - c (else refused)
  min_filter_bits: 12        # fewest fraction bits of a joint's filter format (else refused)
  equivalence_s: 60          # C vs Python float64 comparison per format
  plot_s: 4                  # seconds of the C vs Python angle plot
  bench_ticks: {cortex-m3: 250, avr: 25}   # ticks timed per emulated run (simavr is slow on soft float)
  pins: data/thesis/table03_dspic_pins.csv # OC1..OC4 servo channels per joint
  servo: {centre_us: 1500, us_per_deg: 10.0, min_us: 500, max_us: 2500}  # placeholder calibration until measured
  budget:
    cortex_m3_instructions: 60000   # 10 % of the 600,000 cycles a 30 MIPS dsPIC30F4011 has per 20 ms
    avr_cycles: 320000              # 16 MHz x 20 ms
    avr_fraction: 0.5
    dspic_cycles_per_tick: 600000
  error_targets: {max_deg: 1.0, rms_deg: 0.25, frequency: 0.001}   # fixed / float32 vs float64
  thesis: {tick_work_ms: 21.0}
  # dsPIC30 float library, cycles per operation (Microchip's public sources, common paths; div assumed 4x mul
  # as on the Cortex-M3's soft float) at 30 MIPS: the model of why the thesis' float firmware missed real time
  soft_float_model:
    mips: 30
    cycles: {add: 150, mul: 120, div: 480, cmp: 40}

hardware:
  # Hardware runs (issue 11, docs/hardware.md): the combined human controller on the robot over the
  # serial link (docs/protocol.md), in table playback and on-chip CPG mode, recorded and compared.
  port: virtual          # virtual (host build on a pty) | qemu (Cortex-M3 under QEMU) | a device, e.g. /dev/ttyUSB0
  baud: 115200
  modes: [table, cpg]
  duration_s: 10
  heartbeat_s: 0.2       # the robot's watchdog stops it 0.5 s after the last host frame
  calibrate: true        # sweep and fit the joints first (cpg hw calibrate); the runs send the fit
  core_format: fixed     # number format of the virtual robot's on-chip CPG (a real robot runs what was flashed)
  qemu_icount: shift=5,align=on,sleep=on   # 32 ns per instruction: a 31.25 MIPS core, in real time
  virtual:
    servo_lag_s: 0.03
    supply_v: 6.0        # picks table01's no-load speeds (6 V: 0.10 s / 60 deg hips, 0.09 s knees)
    # the thesis' robot: the knee went to 140 deg when 120 was commanded
    calibration_error: {left_knee: {gain: 1.0, offset_deg: 20.0}}
  sweep: {hip_deg: [-30.0, 30.0], knee_deg: [110.0, 175.0], levels: 6, hold_s: 0.5, settle_s: 0.3}
