$schema: "https://json-schema.org/draft/2020-12/schema"
title: Configuration of the spiking-CPG pipeline
description: config/config.yaml; every stage owns one top-level section.
type: object
additionalProperties: false
required: [seed, recording, report, gait, half_centre, stage1, stage2, canonical, human]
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
        items:
          enum: [gait, half_centre, stage1, stage2, canonical, human]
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
        required: [table, duration_s, figure_s]
        properties:
          table: {type: string}
          duration_s: {type: number, exclusiveMinimum: 0}
          figure_s: {type: number, exclusiveMinimum: 0}
  stage1:
    type: object
  stage2:
    type: object
  canonical:
    type: object
  human:
    type: object
