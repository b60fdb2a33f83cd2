$schema: "https://json-schema.org/draft/2020-12/schema"
title: Configuration of the spiking-CPG pipeline
description: config/config.yaml (shipped inside the package as cpg/io/config.schema.yaml); every stage owns one top-level section.
type: object
additionalProperties: false
required: [seed, recording, report, gait, half_centre, stage1, stage2, canonical, controller, human, physics, closed_loop, firmware, hardware]
properties:
  seed:
    type: integer
    minimum: 0
    description: master seed of the pipeline
  recording:
    type: object
    additionalProperties: false
    required: [periods]
    properties:
      periods:
        type: number
        exclusiveMinimum: 0
        description: simulated periods recorded per network
  report:
    type: object
    additionalProperties: false
    required: [sections]
    properties:
      sections:
        type: array
        minItems: 1
        items:
          enum: [gait, half_centre, stage1, stage2, canonical, human, controller, physics, closed_loop, firmware, hardware]
        uniqueItems: true
  gait:
    type: object
    additionalProperties: false
    required: [series, events, reference_leg, hip_angle, samples_per_cycle]
    properties:
      series: {type: string, description: joint-angle time series CSV (time_s, hip/knee flexion per leg)}
      events: {type: string, description: foot-strike events CSV (time_s, leg, event)}
      reference_leg: {enum: [left, right]}
      hip_angle: {enum: [hip_flexion, thigh_from_vertical]}
      samples_per_cycle: {type: integer, minimum: 4}
  half_centre:
    type: object
    additionalProperties: false
    required: [integrators, rk4, single_neuron, table04, nsga2, table07]
    properties:
      integrators:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [split, joint]}
      rk4:
        type: object
        additionalProperties: false
        required: [t_end_s, h]
        properties:
          t_end_s: {type: number, exclusiveMinimum: 0}
          h: {type: number, exclusiveMinimum: 0}
      single_neuron:
        type: object
        additionalProperties: false
        required: [table, a_on, t_on_s, t_off_s, duration_s]
        properties:
          table: {type: string}
          a_on: {type: number}
          t_on_s: {type: number, minimum: 0}
          t_off_s: {type: number, exclusiveMinimum: 0}
          duration_s: {type: number, exclusiveMinimum: 0}
      table04:
        type: object
        additionalProperties: false
        required: [table, duration_s, steady_tolerance, ginc_variants]
        properties:
          table: {type: string}
          duration_s: {type: number, exclusiveMinimum: 0}
          steady_tolerance: {type: number, exclusiveMinimum: 0, maximum: 1}
          ginc_variants:
            type: array
            items: {type: number, minimum: 0}
      nsga2:
        type: object
        additionalProperties: false
        required: [bounds, fixed, tau_floor, targets, window_ends_s, population, generations, seeds]
        properties:
          bounds: {type: string}
          fixed:
            type: object
            additionalProperties: false
            required: [vthresh, c, b, t_reset]
            properties:
              vthresh: {type: number}
              c: {type: number}
              b: {type: number}
              t_reset: {type: number, exclusiveMinimum: 0}
          tau_floor: {type: number, exclusiveMinimum: 0}
          targets:
            type: array
            minItems: 2
            maxItems: 2
            items: {type: integer, minimum: 0}
          window_ends_s:
            type: array
            minItems: 2
            maxItems: 2
            items: {type: number, exclusiveMinimum: 0}
          population: {type: integer, minimum: 2}
          generations: {type: integer, minimum: 1}
          seeds:
            type: array
            minItems: 1
            items: {type: integer, minimum: 0}
      table07:
        type: object
        additionalProperties: false
        required: [table, duration_s, figure_s, steady_tolerance]
        properties:
          table: {type: string}
          duration_s: {type: number, exclusiveMinimum: 0}
          figure_s: {type: number, exclusiveMinimum: 0}
          steady_tolerance: {type: number, exclusiveMinimum: 0, maximum: 1}
  stage1:
    type: object
    additionalProperties: false
    required: [trial_solution, thesis_table, frequencies_hz, extra_frequencies_hz, threshold_s2, max_generations,
               h_s, integrator, statistics_seeds, ga, use_bounds, bounds]
    properties:
      trial_solution: {type: string, description: "CSV with one row of the stage-1 genes (table10)"}
      thesis_table: {type: string, description: "printed stage-1 results replayed in the report (table12)"}
      frequencies_hz: {$ref: "#/$defs/frequency_list", minItems: 1}
      extra_frequencies_hz: {$ref: "#/$defs/frequency_list"}
      threshold_s2: {type: number, exclusiveMinimum: 0}
      max_generations: {type: integer, minimum: 1}
      h_s: {type: number, exclusiveMinimum: 0}
      integrator: {enum: [split, joint]}
      statistics_seeds: {type: integer, minimum: 0, description: "seeds 0..N-1 of statistics mode; 0 = off"}
      ga: {$ref: "#/$defs/breeder"}
      use_bounds: {type: boolean}
      bounds: {$ref: "#/$defs/bounds", required: [vthresh, a, b, ginc, d, tau, I12]}
  stage2:
    type: object
    additionalProperties: false
    required: [thesis_tables, sweeps, threshold_deg2, max_generations, ga, use_bounds, bounds]
    properties:
      thesis_tables:
        type: object
        additionalProperties: false
        required: [phase, phase_i23x1000]
        properties:
          phase: {type: string, description: "table13, replayed on the table12 oscillators"}
          phase_i23x1000: {type: string, description: "table14, replayed with I23 x 1000"}
      sweeps:
        type: object
        minProperties: 1
        propertyNames: {pattern: "^[a-z][a-z0-9_]*$"}
        additionalProperties:
          type: object
          additionalProperties: false
          required: [frequencies_hz, phases_deg, i23_scale, thesis_grid]
          properties:
            frequencies_hz:
              oneOf:
                - {const: stage1}
                - {$ref: "#/$defs/frequency_list", minItems: 1}
            phases_deg:
              type: array
              minItems: 1
              items: {type: number, exclusiveMinimum: 0, maximum: 360}
            i23_scale: {type: number, exclusiveMinimum: 0}
            thesis_grid: {type: boolean, description: "part of the thesis' experiments (compared with its numbers)"}
      threshold_deg2: {type: number, exclusiveMinimum: 0}
      max_generations: {type: integer, minimum: 1}
      ga: {$ref: "#/$defs/breeder"}
      use_bounds: {type: boolean}
      bounds: {$ref: "#/$defs/bounds", required: [vthresh, a, b, ginc, d, tau, I23]}
  canonical:
    type: object
    additionalProperties: false
    required: [source, stage1_table, stage2_table, phase_deg, thesis_stage1_table, thesis_stage2_table, filters, filters_table, filter_tuning,
               frequencies_hz, settle_periods, output_periods, check_periods, table07, table08, table09,
               geometry, network_filter, filter_demo, gif_fps]
    $defs:
      filter:
        type: object
        additionalProperties: false
        required: [fc1, fc2, A, B]
        properties:
          fc1: {type: number, exclusiveMinimum: 0}
          fc2: {type: number, exclusiveMinimum: 0}
          A: {type: number, minimum: 0}
          B: {type: number}
    properties:
      source: {enum: [pipeline, thesis], description: where the stage-1/2 parameters come from}
      stage1_table: {type: string}
      stage2_table: {type: string}
      phase_deg: {type: number, minimum: 0, exclusiveMaximum: 360, description: "phase of the stage-2 rows used as knee neurons (deg)"}
      thesis_stage1_table: {type: string}
      thesis_stage2_table: {type: string}
      filters: {enum: [table15, tuned], description: filter set written to the outputs (both are reported)}
      filters_table: {type: string, description: per-frequency hip/knee filters (table15 layout)}
      filter_tuning:
        type: object
        additionalProperties: false
        required: [fc2_hz, A, B]
        properties:
          fc2_hz:
            type: object
            additionalProperties: false
            required: [min, max, step]
            properties:
              min: {type: number, exclusiveMinimum: 0}
              max: {type: number, exclusiveMinimum: 0}
              step: {type: number, exclusiveMinimum: 0}
          A: {type: array, minItems: 1, items: {type: number, minimum: 0}}
          B: {type: array, minItems: 1, items: {type: number}}
      frequencies_hz:
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0}
      settle_periods: {type: integer, minimum: 1}
      output_periods: {type: integer, minimum: 1}
      check_periods: {type: integer, minimum: 1}
      table07: {type: string}
      table08: {type: string}
      table09: {type: string}
      geometry: {type: string}
      network_filter: {$ref: "#/properties/canonical/$defs/filter"}
      filter_demo:
        type: object
        additionalProperties: false
        required: [fc1, fc2, adaptive, duration_s, settle_s, psd_fraction, psd_band_max_hz]
        properties:
          fc1: {type: number, exclusiveMinimum: 0}
          fc2: {type: number, exclusiveMinimum: 0}
          adaptive:
            type: object
            additionalProperties: false
            required: [A, B]
            properties:
              A: {type: number, minimum: 0}
              B: {type: number}
          duration_s: {type: number, exclusiveMinimum: 0}
          settle_s: {type: number, minimum: 0}
          psd_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
          psd_band_max_hz: {type: number, exclusiveMinimum: 0}
      gif_fps: {type: integer, minimum: 1}
  controller:
    type: object
    additionalProperties: false
    required: [servo_tick_s, joint_limits_deg, startup, warm_start_periods, precision_check_s, startup_check_s]
    description: what every written controller file carries (docs/controller.md)
    properties:
      servo_tick_s: {type: number, exclusiveMinimum: 0, description: servo PWM period; one command per tick}
      joint_limits_deg:
        type: object
        additionalProperties: false
        required: [hip, knee]
        properties:
          hip: {$ref: "#/$defs/ordered_pair"}
          knee: {$ref: "#/$defs/ordered_pair"}
      startup: {enum: [warm, cold]}
      warm_start_periods: {type: number, exclusiveMinimum: 0}
      precision_check_s: {type: number, exclusiveMinimum: 0, description: s of float32 vs float64 per controller}
      startup_check_s: {type: number, exclusiveMinimum: 0, description: s of cold vs warm start-up per controller}
  human:
    type: object
    additionalProperties: false
    required: [cycle, leg, frequency_hz, sample_spacing_s, hco, hco_table07, t_reset_s, stage1_table,
               initial_genes, initial_column, thesis_results, seed, threshold_deg2, max_generations,
               prune_fraction, accept_below_deg2, ga, refine, combined, statistics_seeds]
    properties:
      cycle: {type: string, description: gait cycle table (phase, time_s, <leg>_<joint>_deg columns)}
      leg: {enum: [left, right]}
      frequency_hz: {type: number, exclusiveMinimum: 0}
      sample_spacing_s: {type: number, exclusiveMinimum: 0}
      hco: {enum: [table07, stage1]}
      hco_table07: {type: string}
      t_reset_s: {type: number, minimum: 0}
      stage1_table: {type: string}
      initial_genes: {type: string}
      initial_column: {type: string}
      thesis_results: {type: string, description: the thesis' human-controller results table}
      seed: {type: integer, minimum: 0}
      threshold_deg2: {type: number, exclusiveMinimum: 0}
      max_generations: {type: integer, minimum: 1}
      prune_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      accept_below_deg2: {type: number, exclusiveMinimum: 0}
      ga: {$ref: "#/$defs/breeder"}
      refine:
        type: object
        additionalProperties: false
        required: [enabled, threshold_deg2, max_generations, restarts, ga, max_neurons]
        properties:
          enabled: {type: boolean}
          threshold_deg2: {type: number, exclusiveMinimum: 0}
          max_generations: {type: integer, minimum: 1}
          restarts: {type: integer, minimum: 1}
          ga: {$ref: "#/$defs/breeder", description: breeder settings that differ from human.ga while refining}
          max_neurons:
            type: object
            additionalProperties: false
            required: [hip, knee]
            properties:
              hip: {type: integer, minimum: 1, maximum: 6}
              knee: {type: integer, minimum: 1, maximum: 6}
      combined:
        type: object
        additionalProperties: false
        required: [periods]
        properties:
          periods: {type: integer, minimum: 2}
      statistics_seeds:
        type: array
        items: {type: integer, minimum: 0}
        uniqueItems: true
        description: one full run per seed and joint (empty = statistics mode off)
  firmware:
    type: object
    additionalProperties: false
    description: the firmware export, its equivalence checks and emulated budgets (docs/firmware.md)
    required: [controllers, formats, targets, range_run_s, headroom, min_v_resolution, min_filter_bits, equivalence_s,
               plot_s, bench_ticks, pins, budget, error_targets, thesis, soft_float_model]
    properties:
      controllers:
        type: object
        additionalProperties: false
        required: [human, canonical]
        properties:
          human: {type: boolean, description: export results/human/combined.yaml}
          canonical: {type: boolean, description: export the Canonical application's controllers}
      formats: {type: array, minItems: 1, uniqueItems: true, items: {enum: [fixed, float32, float64]}}
      targets: {type: array, minItems: 1, uniqueItems: true, items: {enum: [host, cortex-m3, avr]}}
      range_run_s: {type: number, exclusiveMinimum: 0, description: run the fixed-point ranges are measured on}
      headroom: {type: number, minimum: 1}
      min_v_resolution: {type: number, exclusiveMinimum: 0, maximum: 1}
      min_filter_bits: {type: integer, minimum: 1, maximum: 28}
      equivalence_s: {type: number, exclusiveMinimum: 0}
      plot_s: {type: number, exclusiveMinimum: 0}
      bench_ticks:
        type: object
        additionalProperties: false
        required: [cortex-m3, avr]
        properties:
          cortex-m3: {type: integer, minimum: 1, maximum: 65535}
          avr: {type: integer, minimum: 1, maximum: 65535}
      pins: {type: string, description: table03 (dsPIC pins per joint)}
      budget:
        type: object
        additionalProperties: false
        required: [cortex_m3_instructions, avr_cycles, avr_fraction, dspic_cycles_per_tick]
        properties:
          cortex_m3_instructions: {type: number, exclusiveMinimum: 0}
          avr_cycles: {type: number, exclusiveMinimum: 0}
          avr_fraction: {type: number, exclusiveMinimum: 0}
          dspic_cycles_per_tick: {type: number, exclusiveMinimum: 0}
      error_targets:
        type: object
        additionalProperties: false
        required: [max_deg, rms_deg, frequency]
        properties:
          max_deg: {type: number, exclusiveMinimum: 0}
          rms_deg: {type: number, exclusiveMinimum: 0}
          frequency: {type: number, exclusiveMinimum: 0}
      thesis:
        type: object
        additionalProperties: false
        required: [tick_work_ms]
        properties:
          tick_work_ms: {type: number, exclusiveMinimum: 0}
      soft_float_model:
        type: object
        additionalProperties: false
        required: [mips, cycles]
        properties:
          mips: {type: number, exclusiveMinimum: 0}
          cycles:
            type: object
            additionalProperties: false
            required: [add, mul, div, cmp]
            properties:
              add: {type: number, minimum: 0}
              mul: {type: number, minimum: 0}
              div: {type: number, minimum: 0}
              cmp: {type: number, minimum: 0}
  physics:
    type: object
    additionalProperties: false
    description: servo torques and the MuJoCo model of the RedBot on its pole, every gait in both readings (docs/physics.md)
    required: [geometry, servos, supply_v, canonical, human, commands, readings, settle_s, fall_hip_height_m, fall_pitch_deg,
               model, verdict, video, validation, disturbance, sensitivity, search]
    properties:
      geometry: {type: string, description: redbot_geometry.csv (lengths, point masses, hip section)}
      servos: {type: string, description: table01 (stall torque and speed per joint)}
      supply_v: {enum: [4.8, 6.0, 6]}
      canonical: {type: boolean, description: simulate the Canonical application's gaits}
      human: {type: boolean, description: simulate the combined human controller}
      commands: {enum: [controller, csv], description: "controller files run tick by tick, or the 20 ms CSVs' last period repeated"}
      readings:
        type: array
        items: {enum: [locked, free]}
        minItems: 1
        uniqueItems: true
        description: "the pole's attachment: locked (it holds the hips' pitch) and/or free (pitch about the pole)"
      settle_s: {type: number, minimum: 0}
      fall_hip_height_m: {type: number, exclusiveMinimum: 0}
      fall_pitch_deg: {type: number, exclusiveMinimum: 0, maximum: 180}
      model:
        type: object
        additionalProperties: false
        required: [friction, timestep_s, integrator, contact_timeconst_s, contact_dampratio, pole_length_m, pole_mass_kg,
                   torso_mass_kg, torso_depth_m, torso_width_m, servo_case_m, foot_length_m, foot_width_m, foot_height_m,
                   full_drive_error_deg, deadband_deg, gear_play_deg, motor_time_constant_s, servo_damping_ratio, pwm_period_s,
                   hip_range_deg, knee_range_deg]
        properties:
          friction: {type: number, exclusiveMinimum: 0}
          timestep_s: {type: number, exclusiveMinimum: 0, maximum: 0.02, description: must divide the 20 ms servo tick}
          integrator: {enum: [Euler, RK4, implicit, implicitfast]}
          contact_timeconst_s: {type: number, exclusiveMinimum: 0}
          contact_dampratio: {type: number, exclusiveMinimum: 0}
          pole_length_m: {type: number, exclusiveMinimum: 0}
          pole_mass_kg: {type: number, exclusiveMinimum: 0}
          torso_mass_kg: {type: number, exclusiveMinimum: 0}
          torso_depth_m: {type: number, exclusiveMinimum: 0}
          torso_width_m: {type: number, exclusiveMinimum: 0}
          servo_case_m: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 3, maxItems: 3}
          foot_length_m: {type: number, exclusiveMinimum: 0}
          foot_width_m: {type: number, exclusiveMinimum: 0}
          foot_height_m: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 0.05}
          full_drive_error_deg: {type: number, exclusiveMinimum: 0}
          deadband_deg: {type: number, minimum: 0}
          gear_play_deg: {type: number, minimum: 0}
          motor_time_constant_s: {type: number, exclusiveMinimum: 0}
          servo_damping_ratio: {type: number, minimum: 0, description: "the unloaded servo loop's damping ratio (its velocity feedback); 0 = back-EMF only"}
          pwm_period_s: {type: number, exclusiveMinimum: 0}
          hip_range_deg: {$ref: "#/$defs/ordered_pair", description: mechanical stops of the hips (thesis angle)}
          knee_range_deg: {$ref: "#/$defs/ordered_pair", description: "mechanical stops of the knees (180 = straight, the upper stop may not pass it)"}
      verdict:
        type: object
        additionalProperties: false
        required: [min_strides, max_flight_excess_pp, speed_fraction, min_alternating_share, landings_per_period, debounce_s,
                   swing_clearance_m, max_slip_per_m, max_saturation_pct]
        properties:
          min_strides: {type: number, exclusiveMinimum: 0}
          max_flight_excess_pp: {type: number, minimum: 0}
          speed_fraction: {$ref: "#/$defs/ordered_pair"}
          min_alternating_share: {type: number, minimum: 0, maximum: 1}
          landings_per_period: {$ref: "#/$defs/ordered_pair"}
          debounce_s: {type: number, minimum: 0}
          swing_clearance_m: {type: number, minimum: 0}
          max_slip_per_m: {type: number, exclusiveMinimum: 0}
          max_saturation_pct: {type: number, minimum: 0, maximum: 100}
      video:
        type: object
        additionalProperties: false
        required: [seconds, fps, playback, width, height]
        properties:
          seconds: {type: number, exclusiveMinimum: 0}
          fps: {type: number, exclusiveMinimum: 0, maximum: 60}
          playback: {type: number, exclusiveMinimum: 0, description: video speed as a multiple of real time}
          width: {type: integer, minimum: 64, maximum: 1920}
          height: {type: integer, minimum: 64, maximum: 1080}
      validation:
        type: object
        additionalProperties: false
        required: [duration_s, dspic, playback, knee_fault]
        properties:
          duration_s: {type: number, exclusiveMinimum: 0}
          dspic:
            type: object
            additionalProperties: false
            required: [controller, frame_s, frequency_hz]
            properties:
              controller: {type: string, description: the reduced Double Bump Network 2 controller file}
              frame_s: {type: number, exclusiveMinimum: 0, description: wall time per 20 ms network tick on the dsPIC (40 ms)}
              frequency_hz: {type: number, exclusiveMinimum: 0}
          playback:
            type: object
            additionalProperties: false
            required: [table]
            properties:
              table: {type: string, description: the human controller's playback table (20 ms rows)}
          knee_fault:
            type: object
            additionalProperties: false
            required: [joint, commanded_deg, reached_deg, duration_s]
            properties:
              joint: {enum: [left_hip, left_knee, right_hip, right_knee]}
              commanded_deg: {type: number, exclusiveMaximum: 180}
              reached_deg: {type: number, maximum: 180}
              duration_s: {type: number, exclusiveMinimum: 0}
      disturbance:
        type: object
        additionalProperties: false
        required: [seed, push_after_s, push_strides, push_phases, push_duration_s, push_n_s, after_push_s,
                   slopes_deg, frictions, payload_fractions, step_down_m, step_at_m, record]
        properties:
          seed: {type: integer, minimum: 0}
          push_after_s: {type: number, minimum: 0}
          push_strides: {type: integer, minimum: 1}
          push_phases: {type: integer, minimum: 1}
          push_duration_s: {type: number, exclusiveMinimum: 0}
          push_n_s: {type: array, items: {type: number}}
          after_push_s: {type: number, minimum: 0}
          slopes_deg: {type: array, items: {type: number, minimum: -30, maximum: 30}}
          frictions: {type: array, items: {type: number, exclusiveMinimum: 0}}
          payload_fractions: {type: array, items: {type: number, minimum: 0}}
          step_down_m: {type: number, minimum: 0, maximum: 0.05}
          step_at_m: {type: number, exclusiveMinimum: 0}
          record: {enum: [all, none, sample], description: "which scenarios are recorded (a recording costs more CPU than its run)"}
          batch_pushes: {type: boolean, description: "pushes on the batched evaluator (same falls and distances, ~4x cheaper measured, no contacts: airborne time not measured); default false"}
      sensitivity:
        type: object
        additionalProperties: false
        required: [gait, pitch, duration_s, factors, record]
        properties:
          gait: {type: string, description: "a physics gait name (canonical_<f>hz or human_combined)"}
          pitch: {enum: [locked, free]}
          duration_s: {type: number, exclusiveMinimum: 0}
          factors: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 1}
          record: {enum: [all, none, sample], description: which runs are recorded}
      search:
        type: object
        additionalProperties: false
        required: [enabled, pitch, frequencies_hz, seed, duration_s, max_slip_per_m, max_saturation_pct, penalty_m_s, max_generations, bounds, ga]
        properties:
          enabled: {type: boolean}
          pitch: {enum: [locked, free]}
          frequencies_hz: {$ref: "#/$defs/frequency_list", description: Canonical frequencies to tune (each must be in canonical.frequencies_hz)}
          seed: {type: integer, minimum: 0}
          duration_s: {type: number, minimum: 1}
          max_slip_per_m: {type: number, exclusiveMinimum: 0}
          max_saturation_pct: {type: number, minimum: 0, maximum: 100}
          penalty_m_s: {type: number, minimum: 0}
          max_generations: {type: integer, minimum: 1}
          bounds:
            type: object
            additionalProperties: false
            required: [hip_amplitude, knee_flexion, knee_lag]
            properties:
              hip_amplitude: {$ref: "#/$defs/positive_pair"}
              knee_flexion: {$ref: "#/$defs/positive_pair"}
              knee_lag: {$ref: "#/$defs/positive_pair"}
          ga: {$ref: "#/$defs/breeder"}
  closed_loop:
    type: object
    additionalProperties: false
    description: the closed-loop stage (issue 22 items 2-5, docs/closed_loop.md)
    required: [seed, readings, nthread, sensors, max_generations, sample, ga, scenarios, bases, robustness, ablation, prc, drive]
    properties:
      seed: {type: integer, minimum: 0}
      readings: {type: array, minItems: 1, uniqueItems: true, items: {enum: [locked, free]}}
      nthread: {type: integer, minimum: 1, maximum: 64}
      sensors:
        type: object
        additionalProperties: false
        properties:
          adc_noise_counts: {type: number, minimum: 0}
          delay_ticks: {type: integer, minimum: 0, maximum: 50}
          switch_threshold_n: {type: number, minimum: 0}
      max_generations: {type: integer, minimum: 1}
      sample: {type: integer, minimum: 0, description: disturbed scenarios per generation (plus the nominal run)}
      ga: {$ref: "#/$defs/breeder"}
      scenarios:
        allOf:
          - {$ref: "#/$defs/scenario_set"}
        not: {required: [record], description: "the stage records none of these runs"}
      bases:
        type: object
        minProperties: 1
        description: "physics gait name (human_combined, canonical_<f>hz) -> its genome"
        additionalProperties:
          type: object
          additionalProperties: false
          required: [terms]
          properties:
            delay_ticks: {type: integer, minimum: 0, maximum: 100}
            pulses:
              type: object
              additionalProperties:
                type: object
                additionalProperties: false
                required: [edge, ticks]
                properties:
                  edge: {enum: [rising, falling]}
                  ticks: {type: integer, minimum: 1, maximum: 50}
                  threshold: {type: number}
            terms:
              type: array
              minItems: 1
              items:
                type: object
                additionalProperties: false
                required: [input, kind, neuron, bound]
                properties:
                  input: {type: string}
                  kind: {enum: [gain, pulse]}
                  neuron: {type: string}
                  bound: {type: number, exclusiveMinimum: 0}
            drive:
              type: object
              additionalProperties: false
              required: [neurons, levels]
              properties:
                neurons: {type: array, minItems: 1, items: {type: string}}
                levels: {type: array, minItems: 2, items: {type: number}}
            pitch_ablation:
              type: array
              items:
                type: object
                additionalProperties: false
                required: [neuron, bound]
                properties:
                  neuron: {type: string}
                  bound: {type: number, exclusiveMinimum: 0}
      robustness:
        allOf:
          - {$ref: "#/$defs/scenario_set"}
        not: {required: [record], description: "the stage records its video push runs only"}
        type: object
        required: [bases, trials, survive_pct, walk_fraction]
        properties:
          bases: {type: array, uniqueItems: true, items: {type: string}, description: "bases of closed_loop.bases judged"}
          trials: {type: integer, minimum: 1}
          survive_pct: {type: number, minimum: 0, maximum: 100}
          walk_fraction: {type: number, minimum: 0, maximum: 1}
      ablation:
        type: object
        additionalProperties: false
        required: [bases, readings]
        description: "NOT ON THE REDBOT: the GA with a body-pitch sensor (bases.<base>.pitch_ablation)"
        properties:
          bases: {type: array, uniqueItems: true, items: {type: string}}
          readings: {type: array, uniqueItems: true, items: {enum: [locked, free]}}
      prc:
        type: object
        additionalProperties: false
        required: [phases, push_n_s, push_duration_s, push_after_s, measure_after_periods, measure_periods]
        properties:
          phases: {type: integer, minimum: 1}
          push_n_s: {type: number}
          push_duration_s: {type: number, exclusiveMinimum: 0}
          push_after_s: {type: number, minimum: 0}
          measure_after_periods: {type: number, minimum: 0}
          measure_periods: {type: integer, minimum: 1}
      drive:
        type: object
        additionalProperties: false
        required: [map_ticks, targets_hz, segment_s, tolerance]
        properties:
          map_ticks: {type: integer, minimum: 50}
          targets_hz: {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0}}
          segment_s: {type: number, exclusiveMinimum: 0}
          tolerance: {type: number, exclusiveMinimum: 0, maximum: 1}
  hardware:
    type: object
    additionalProperties: false
    description: hardware runs over the serial link, on a virtual robot or a real one (docs/hardware.md)
    required: [port, baud, modes, duration_s, heartbeat_s, calibrate, core_format, qemu_icount, virtual, sweep]
    properties:
      port: {type: string, minLength: 1, description: "virtual | qemu | a serial device or pyserial URL"}
      baud: {type: integer, minimum: 1200, maximum: 4000000}
      modes: {type: array, minItems: 1, uniqueItems: true, items: {enum: [table, cpg]}}
      duration_s: {type: number, exclusiveMinimum: 0, maximum: 3600}
      heartbeat_s: {type: number, exclusiveMinimum: 0, maximum: 0.4, description: must stay below the 0.5 s watchdog}
      calibrate: {type: boolean}
      core_format: {enum: [fixed, float32, float64]}
      qemu_icount: {type: string, minLength: 1, description: "QEMU -icount option of the qemu robot"}
      virtual:
        type: object
        additionalProperties: false
        required: [servo_lag_s, supply_v, calibration_error]
        properties:
          servo_lag_s: {type: number, minimum: 0.001, maximum: 1}
          supply_v: {enum: [4.8, 6.0]}
          calibration_error:
            type: object
            additionalProperties: false
            properties:
              left_hip: {$ref: "#/$defs/hardware_cal_error"}
              left_knee: {$ref: "#/$defs/hardware_cal_error"}
              right_hip: {$ref: "#/$defs/hardware_cal_error"}
              right_knee: {$ref: "#/$defs/hardware_cal_error"}
      sweep:
        type: object
        additionalProperties: false
        required: [hip_deg, knee_deg, levels, hold_s, settle_s]
        properties:
          hip_deg: {type: array, minItems: 2, maxItems: 2, items: {type: number, minimum: -90, maximum: 90}}
          knee_deg: {type: array, minItems: 2, maxItems: 2, items: {type: number, minimum: 60, maximum: 180}, description: "inside the knees' mechanical stops (cpg.hardware.plan.MECHANICAL_RANGE_DEG)"}
          levels: {type: integer, minimum: 2, maximum: 50}
          hold_s: {type: number, exclusiveMinimum: 0, maximum: 10}
          settle_s: {type: number, minimum: 0, maximum: 10}
      retune:
        type: object
        additionalProperties: false
        description: on-line re-tuning over the link (protocol v3, docs/hardware.md "Re-tuning"), rule hardware_retune
        required: [param_sets, schedule, duration_s]
        properties:
          param_sets: {type: array, minItems: 1, maxItems: 8, items: {type: string, minLength: 1}, description: "controller files: set 0 (the run's), 1, ..."}
          schedule: {type: string, minLength: 1, description: "cpg hw run --retune: T:params=K and T:drive=X items"}
          duration_s: {type: number, exclusiveMinimum: 0, maximum: 3600}
      faults:
        type: object
        additionalProperties: false
        description: the fault runs on the virtual RedBot's physics plant (docs/hardware.md "Faults"), rule hardware_faults
        required: [controller, onset_s, duration_s, seed]
        properties:
          controller: {type: string, minLength: 1}
          onset_s: {type: number, minimum: 0, maximum: 60}
          duration_s: {type: number, exclusiveMinimum: 0, maximum: 600}
          seed: {type: integer, minimum: 0}
      closed_loop:
        type: object
        additionalProperties: false
        description: a closed-loop controller on the virtual RedBot's physics plant (docs/hardware.md "Closed loop on the chip"), rule hardware_closed_loop
        required: [controller, duration_s, core_format, ports]
        properties:
          controller: {type: string, minLength: 1}
          duration_s: {type: number, exclusiveMinimum: 0, maximum: 3600}
          core_format: {enum: [fixed, float32, float64]}
          ports:
            type: array
            minItems: 1
            uniqueItems: true
            items: {enum: [virtual, qemu]}
            description: the emulated chips the closed loop runs on (virtual = the host build, qemu = the Cortex-M3)

$defs:
  scenario_set:
    type: object
    description: a disturbance scenario set in the layout of physics.disturbance (cpg/physics/disturbance.py)
    required: [seed, push_after_s, push_strides, push_phases, push_duration_s, push_n_s, after_push_s,
               slopes_deg, frictions, payload_fractions, step_down_m, step_at_m]
    properties:
      seed: {type: integer, minimum: 0}
      push_after_s: {type: number, minimum: 0}
      push_strides: {type: integer, minimum: 1}
      push_phases: {type: integer, minimum: 1}
      push_duration_s: {type: number, exclusiveMinimum: 0}
      push_n_s: {type: array, items: {type: number}}
      after_push_s: {type: number, minimum: 0}
      slopes_deg: {type: array, items: {type: number, minimum: -30, maximum: 30}}
      frictions: {type: array, items: {type: number, exclusiveMinimum: 0}}
      payload_fractions: {type: array, items: {type: number, minimum: 0}}
      step_down_m: {type: number, minimum: 0, maximum: 0.05}
      step_at_m: {type: number, exclusiveMinimum: 0}
      record: {enum: [all, none, sample]}
  positive_pair:
    type: array
    items: {type: number, exclusiveMinimum: 0}
    minItems: 2
    maxItems: 2
  ordered_pair:
    type: array
    items: {type: number}
    minItems: 2
    maxItems: 2
  frequency_list:
    type: array
    items: {type: number, exclusiveMinimum: 0}
    uniqueItems: true
  bounds:
    type: object
    additionalProperties:
      type: array
      items: {type: number}
      minItems: 2
      maxItems: 2
  breeder:
    type: object
    additionalProperties: false
    properties:
      population: {type: integer, minimum: 3}
      init_spread: {type: number, exclusiveMinimum: 0}
      truncation: {type: number, exclusiveMinimum: 0, maximum: 1}
      recombination_extension: {type: number, minimum: 0}
      sigma_initial: {type: number, exclusiveMinimum: 0}
      sigma_min: {type: number, exclusiveMinimum: 0}
      sigma_max: {type: number, exclusiveMinimum: 0}
      adapt_factor: {type: number, minimum: 1}
      target_success: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      sigma_spread: {type: number, minimum: 1, default: 1, description: "per-child sigma log-uniform in [sigma/spread, sigma*spread]; 1 = off"}
      elite_children: {type: number, minimum: 0, exclusiveMaximum: 1, default: 0, description: "fraction of children that mutate the elite alone; 0 = off"}
  hardware_cal_error:
    type: object
    additionalProperties: false
    properties:
      gain: {type: number, minimum: 0.5, maximum: 2}
      offset_deg: {type: number, minimum: -45, maximum: 45}
