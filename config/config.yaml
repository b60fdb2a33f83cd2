# The one configuration of the pipeline, validated against cpg/io/config.schema.yaml.
# Every seed, target, threshold and filter setting the stages use lives here.

# Master seed; stages derive their own streams from it unless they set their own.
seed: 2006

recording:
  # simulated periods recorded per network (MCAP + rerun .rrd)
  periods: 3

report:
  # order of the report's sections (each a stage's results/<stage>/section.html)
  sections: [gait, half_centre, stage1, stage2, canonical, human, controller, physics, closed_loop, firmware, hardware]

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
  # integrators to run the half-centres with (docs/model.md#the-neuron); the first is the one the figures show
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
  # OSCILLATIONS sweep (docs/model.md#parameter-search): frequencies in order, behavioural memory from table10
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
  # PHASES sweeps (docs/model.md#parameter-search); each: targets = frequencies x phases in order, first trial =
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
  # Spikes -> joint angles (docs/model.md#the-filter, docs/model.md#walking-networks, docs/model.md#canonical-application); docs/networks.md.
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
# (docs/model.md#scaling); the hip's +-45 deg keeps the stance leg's hip at least 0.71 of the leg's length
# above the ground (the boom holds the hips). Limits widen to a design range that needs more.
controller:
  servo_tick_s: 0.02
  joint_limits_deg: {hip: [-45.0, 45.0], knee: [120.0, 180.0]}
  startup: warm            # warm: start from the state recorded after warm_start_periods; cold: from rest
  warm_start_periods: 2    # periods from rest before the start-up state is recorded (rounded up to a tick)
  precision_check_s: 60    # length of the float32 vs float64 comparison of every written controller
  startup_check_s: 10      # length of the cold-start vs warm-start comparison

human:
  # Human-like controller (docs/model.md#human-like-controller): Figure 54 network evolved per joint, pruned, combined.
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
  # statistics mode: the whole protocol once per seed, one Snakemake job per joint and seed (3 by default: the
  # distribution over 100 seeds is config/presets/statistics.yaml; seeds 4-6 were a third of this stage's CPU time, 23 of 70 s)
  statistics_seeds: [1, 2, 3]

physics:
  # Does it walk? (issues 12 and 21, docs/physics.md): every gait through the thesis' glued-foot
  # torque analysis (chapter 6) and a MuJoCo model of the RedBot on its pole, in both readings
  # of the pole's attachment; the validation against the thesis' hardware observations, the
  # disturbance baseline and the sensitivity of every assumed number.
  geometry: data/thesis/redbot_geometry.csv
  servos: data/thesis/table01_servos.csv
  supply_v: 6.0              # table01 column set: 4.8 or 6 V (the thesis ran the servos at 6 V)
  # gaits: the Canonical application at canonical.frequencies_hz and the combined human controller
  canonical: true
  human: true
  # controller: run each controller file tick by tick (results/canonical/application/<f>hz.yaml,
  # results/human/combined.yaml); csv: repeat the last period of its 20 ms table (<f>hz.csv, combined.csv)
  commands: controller
  # both readings of the pole's attachment (chapter 5): locked = the pole holds the hips' pitch,
  # free = the robot turns about the pole's long axis ("allowing it to fall over in the sagittal plane")
  readings: [locked, free]
  settle_s: 0.5              # not measured: the robot lands on its feet first; a run lasts settle + verdict.min_strides periods
  fall_hip_height_m: 0.1     # a fall: the hips below half the leg length ...
  fall_pitch_deg: 57.0       # ... or the torso pitched more than 1 rad about the pole
  model:
    friction: 0.5            # sliding friction, stumps on the floor: hard plastic / aluminium on a hard floor is 0.3-0.6
    timestep_s: 0.001
    integrator: implicitfast
    contact_timeconst_s: 0.02  # MuJoCo's default contact softness (solref) ...
    contact_dampratio: 1.0     # ... critically damped
    pole_length_m: 1.0       # assumed (the thesis gives none): the robot walks on a circle of this radius
    pole_mass_kg: 0.2        # a uniform rod whose weight on the hips is the geometry table's 100 g (m1)
    torso_mass_kg: 0.04      # the hip section (80 mm tall, geometry table): an assumed 40 g aluminium bracket
    torso_depth_m: 0.04      # assumed
    torso_width_m: 0.06      # assumed: spans the two legs 60 mm apart
    servo_case_m: [0.035, 0.02, 0.04]  # servo case along the limb, sagittal, lateral (a standard servo's 40 x 20 x 37 mm)
    foot_length_m: 0.03      # stump feet ("for feet the RedBot has stumps"): an assumed 30 x 20 mm sole, 10 mm thick
    foot_width_m: 0.02
    foot_height_m: 0.01
    full_drive_error_deg: 5.0  # the servo's drive saturates at 5 deg of error (the old kp: stall torque at ~5 deg)
    deadband_deg: 0.1        # Futaba's ~2 us dead band (~0.2 deg wide at ~10 us per deg)
    gear_play_deg: 0.5       # output backlash of a hobby servo's spur gear train (~0.5 deg)
    motor_time_constant_s: 0.01  # DC micro motor mechanical time constant (5-20 ms): the reflected rotor inertia
    servo_damping_ratio: 1.0  # the unloaded servo steps without overshoot: its amplifier's back-EMF velocity feedback (docs/physics.md)
    pwm_period_s: 0.02       # the servo's setpoint is refreshed every PWM frame (geometry table: 20 ms)
    hip_range_deg: [-90.0, 90.0]   # mechanical stops (without the knee's, a stance knee buckled to 210 deg)
    knee_range_deg: [60.0, 180.0]
  verdict:
    min_strides: 20          # walks = over at least 20 strides ...
    max_flight_excess_pp: 2.0  # ... flight at most the commands' glued-kinematics need + 2 percentage points ...
    speed_fraction: [0.5, 1.2]  # ... speed within this fraction of the no-slip speed ...
    min_alternating_share: 0.9  # ... at least 90 % of consecutive landings by opposite feet ...
    landings_per_period: [0.9, 1.1]  # ... and each foot landing once per period; no fall
    debounce_s: 0.03         # a lift-off shorter than this is contact chatter, not a step
    swing_clearance_m: 0.005  # a foot the commands hold this far above the other is in swing (scuffing)
    max_slip_per_m: 0.3      # reported, not part of "walks" (the real robot's feet slipped)
    max_saturation_pct: 5.0  # reported
  video: {seconds: 4.0, fps: 12, playback: 1.0, width: 400, height: 300}  # 4 s of walking at real time (2 s at half speed was too short to see a stride)
  # the thesis' hardware observations (chapter 14, Figure 45, the human controller's playback)
  validation:
    duration_s: 60.0         # "walked" for 60 s
    dspic: {controller: results/canonical/networks_1p5hz/reduced_double_bump.yaml, frame_s: 0.04, frequency_hz: 0.75}
    playback: {table: results/human/playback_table.csv}
    knee_fault: {joint: right_knee, commanded_deg: 120.0, reached_deg: 140.0, duration_s: 20.0}
  # the disturbance scenario set (cpg/physics/disturbance.py), run open loop on every gait as the baseline.
  # A scenario lasts push_after_s + (push_strides + 1) periods + after_push_s. Default: the push ladder
  # in the first stride (pitch free costs nothing: it falls before the push; CPU in docs/physics.md);
  # config/presets/physics_full.yaml: finer magnitudes in a seeded one of 3 strides.
  disturbance:
    seed: 21
    push_after_s: 1.0        # pushes start after this much of the run ...
    push_strides: 1          # ... in one of this many strides (seeded) ...
    push_phases: 8           # ... at this many phases of the period
    push_duration_s: 0.02
    # a ladder doubling from 0.02 N s, both directions, to the cap 0.64 N s: a hand shoving at <= 2 m/s moves the
    # hips at most at its own speed, 2 m/s x 0.28 kg (robot 0.212 kg + the pole's inertia at the hips, 0.2 / 3 kg)
    # = 0.56 N s (docs/physics.md); a rung above one that fells every phase is not run
    push_n_s: [0.02, 0.04, 0.08, 0.16, 0.32, 0.64, -0.02, -0.04, -0.08, -0.16, -0.32, -0.64]
    after_push_s: 1.0
    slopes_deg: [5.0, -5.0]
    frictions: [0.3, 1.0]
    payload_fractions: [0.5, 1.0]
    step_down_m: 0.01
    step_at_m: 0.1
    record: sample           # recordings (MCAP + .rrd) of the scenarios: all, none, or sample (the nominal, the first fall, the fell90 push)
    batch_pushes: true       # pushes on the batched evaluator: the driver's falls and distances, ~4x cheaper; false also measures the airborne time
  # every assumed parameter at 0.5x and 2x on one gait, short runs (cpg/physics/sensitivity.py)
  sensitivity:
    gait: human_combined
    pitch: locked
    duration_s: 5.0
    factors: [0.5, 2.0]
    record: sample           # recordings of the runs: all, none, or sample (the base and the one moving the flight most)
  # beyond the thesis: the contact simulation as the GA objective for the Canonical readout
  # (hip scaling, knee scaling, knee lag; cpg/physics/search.py). Off by default.
  search:
    enabled: false
    pitch: locked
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
  # servo pulses: the servos' nominal mapping (cpg.robot.servos.nominal_pulse_us, the serial link's too) until measured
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
  # on-line re-tuning over the link (issue 23 item 3, protocol v3 LOAD_PARAMS): the Canonical gait at 1 Hz, its
  # 1.5 Hz parameter set from 8 s, 1 Hz again from 16 s, each switch at a period boundary (the project has no
  # 0.75 Hz controller: canonical.frequencies_hz steps by 0.5 Hz); on the physics plant with a virtual robot
  retune:
    param_sets: [results/canonical/application/1hz.yaml, results/canonical/application/1.5hz.yaml]
    schedule: "8:params=1,16:params=0"
    duration_s: 24
  # faults a robot has (issue 23 item 5): a fault-free run, then each fault from onset_s on (stuck foot switch,
  # noisy and open potentiometer, stalled knee servo, brown-out), on the virtual robot's physics plant
  faults: {controller: results/human/combined.yaml, onset_s: 2.0, duration_s: 8.0, seed: 0}
  # the evolved closed loop (issue 22) on the virtual RedBot's physics plant, its sensors read on the chip (issue 23
  # item 2); fixed core: its formats are sized on the controller's 60 s physics walk (docs/firmware.md, docs/hardware.md)
  closed_loop: {controller: results/closed_loop/human_combined_locked/controller.yaml, duration_s: 10, core_format: fixed, ports: [virtual, qemu]}

closed_loop:
  # Closed loop (issue 22 items 2-5, docs/closed_loop.md): sensor feedback (foot switches, joint angles) into
  # evolved open-loop controllers, evolved with the breeder GA in the contact simulation on a seeded sample of
  # disturbance scenarios; then open loop vs closed loop on the same scenarios, the phase-response curve and
  # the speed change through the tonic drive. Bases are physics gaits (physics_gaits: human_combined, canonical_<f>hz).
  seed: 22
  readings: [locked, free]   # the pole readings each base is evolved and judged in (docs/physics.md)
  nthread: 1                 # threads of the batched physics (2 cores are shared by the whole pipeline)
  sensors: {adc_noise_counts: 0.5, delay_ticks: 0}   # cpg.physics.sensors.SensorSettings; the controller adds its own 1-tick delay
  max_generations: 4
  sample: 3                  # disturbed scenarios per generation (plus the nominal run), drawn anew each generation from the seed
  ga: {population: 10, init_spread: 1.5, truncation: 0.3, sigma_initial: 0.3, sigma_min: 0.01, sigma_max: 1.0}
  # the scenarios the GA judges on (the layout of physics.disturbance; cpg/physics/disturbance.py)
  scenarios:
    seed: 22
    push_after_s: 1.0
    push_strides: 2
    push_phases: 8
    push_duration_s: 0.02
    push_n_s: [0.5, -0.5]
    after_push_s: 1.0
    slopes_deg: [5.0, -5.0]
    frictions: [0.3]
    payload_fractions: [0.5, 1.0]
    step_down_m: 0.01
    step_at_m: 0.1
  # which inputs enter which neurons (genes: each current within [-bound, bound]; the GA starts from all 0, the
  # open loop). Currents are in the network's units: the human controller's half-centre inhibits with 127181,
  # the Canonical network's with 14656 (their files); pulse bounds are about 1.5x that, angle gains that over ~30 deg.
  bases:
    human_combined:
      delay_ticks: 1
      pulses: {left_foot: {edge: rising, ticks: 3}, right_foot: {edge: rising, ticks: 3}}
      terms:
        - {input: left_foot, kind: pulse, neuron: CPG1, bound: 200000.0}
        - {input: left_foot, kind: pulse, neuron: CPG2, bound: 200000.0}
        - {input: right_foot, kind: pulse, neuron: CPG1, bound: 200000.0}
        - {input: right_foot, kind: pulse, neuron: CPG2, bound: 200000.0}
        - {input: left_hip_angle, kind: gain, neuron: CPG1, bound: 100.0}
        - {input: right_hip_angle, kind: gain, neuron: CPG2, bound: 100.0}
      # the tonic drive (gain 1: the level is the current into these neurons), not evolved; its levels measured for
      # the drive-to-frequency map (the human half-centre's own drive a is 150: beyond about -120 .. +60 it stops)
      drive: {neurons: [CPG1, CPG2], levels: [-120.0, -100.0, -75.0, -50.0, -25.0, 0.0, 25.0, 40.0, 50.0, 60.0, 75.0]}
      # the ablation's body-pitch gains (per deg; NOT ON THE REDBOT, closed_loop.ablation): the half-centre and the hip neurons
      pitch_ablation:
        - {neuron: CPG1, bound: 3000.0}
        - {neuron: CPG2, bound: 3000.0}
        - {neuron: left_hip_CPG3, bound: 3000.0}
        - {neuron: right_hip_CPG3, bound: 3000.0}
        - {neuron: left_hip_CPG6, bound: 3000.0}
        - {neuron: right_hip_CPG6, bound: 3000.0}
    canonical_1hz:
      delay_ticks: 1
      pulses: {left_foot: {edge: rising, ticks: 3}, right_foot: {edge: rising, ticks: 3}}
      terms:
        - {input: left_foot, kind: pulse, neuron: CPG1, bound: 20000.0}
        - {input: left_foot, kind: pulse, neuron: CPG2, bound: 20000.0}
        - {input: right_foot, kind: pulse, neuron: CPG1, bound: 20000.0}
        - {input: right_foot, kind: pulse, neuron: CPG2, bound: 20000.0}
        - {input: left_hip_angle, kind: gain, neuron: CPG1, bound: 300.0}
        - {input: right_hip_angle, kind: gain, neuron: CPG2, bound: 300.0}
      drive: {neurons: [CPG1, CPG2], levels: [-4000.0, -3000.0, -2000.0, -1000.0, 0.0, 1000.0, 2000.0, 2500.0]}
  # open loop vs closed loop on the same scenarios and seeds (item 3): trials differ by the push's stride and the
  # ADC noise seed; a cell survives when >= survive_pct of its trials do
  robustness:
    bases: [human_combined]  # the bases judged (each in every reading); the preset adds the Canonical gait
    seed: 23
    trials: 20
    survive_pct: 90.0
    walk_fraction: 0.5       # "carried while walking": survived and >= this fraction of the nominal distance
    push_after_s: 1.0
    push_strides: 3
    push_phases: 8
    push_duration_s: 0.02
    push_n_s: [1.0, -1.0]    # the locked robot survives every push up to 4 N s (docs/physics.md); the preset sweeps a ladder
    after_push_s: 1.0
    slopes_deg: [5.0, -5.0]
    frictions: [0.3, 1.0]
    payload_fractions: [0.5, 1.0, 2.0]
    step_down_m: 0.01
    step_at_m: 0.1
  # the ablation (NOT ON THE REDBOT): the same GA with a body-pitch sensor as one more input (bases.<base>.pitch_ablation),
  # to ask whether pitch-free walking needs one
  ablation: {bases: [human_combined], readings: [free]}
  # phase-response curve (item 4): a push at each phase, the shift of the left hip's command crossings
  prc: {phases: 8, push_n_s: 0.5, push_duration_s: 0.02, push_after_s: 1.0, measure_after_periods: 2, measure_periods: 5}
  # speed through the drive (item 5): the network's frequency at each base's drive levels (no physics), then one
  # closed-loop run of the evolved controller stepping through the targets, segment_s each
  drive:
    map_ticks: 500
    targets_hz: [0.75, 1.5, 1.0]
    segment_s: 6.0
    tolerance: 0.05          # settled: two strides in a row within 5 % of where the segment ends (its last two strides)
