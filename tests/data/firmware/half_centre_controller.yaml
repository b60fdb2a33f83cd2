format: cpg-controller
format_version: 1
name: half_centre_hip
servo_tick_s: 0.02
network:
  h: 0.002
  order: gauss-seidel
  integrator: split
  neurons:
  - name: CPG1
    vthresh: 0.4
    a: 10.0
    b: 20.0
    ginc: 0.015
    d: -25.94
    tau: 1.63
    c: 0.0
    t_reset: 0.3
  - name: CPG2
    vthresh: 0.4
    a: 10.0
    b: 20.0
    ginc: 0.015
    d: -25.94
    tau: 1.63
    c: 0.0
    t_reset: 0.3
  connections:
  - source: CPG1
    target: CPG2
    weight: -2000.0
  - source: CPG2
    target: CPG1
    weight: -2000.0
readout:
  joints:
  - name: left_hip
    terms:
      CPG1: 1.0
      CPG2: -1.0
    filter:
      fc1: 15.0
      fc2: 2.0
      A: 140.0
      B: 15.0
    range_deg:
    - -20.0
    - 25.0
    scale:
      positive: 0.04033727616520603
      negative: 0.040319872076497475
    limits_deg:
    - -18.0
    - 22.0
startup:
  policy: cold
calibration:
  window_s:
  - 1.0
  - 4.0
provenance:
  fixture: tests/data/firmware
