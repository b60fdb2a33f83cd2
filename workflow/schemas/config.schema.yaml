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
  half_centre:
    type: object
  stage1:
    type: object
  stage2:
    type: object
  canonical:
    type: object
  human:
    type: object
