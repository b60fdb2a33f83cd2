format: cpg-controller
format_version: 2
name: human_closed_loop
servo_tick_s: 0.02
network:
  h: 0.002
  order: gauss-seidel
  integrator: split
  neurons:
  - name: CPG1
    vthresh: 0.4
    a: 150.0
    b: 50.0
    ginc: 0.2736
    d: -35.0
    tau: 1.6251
    c: 0.0
    t_reset: 0.3
  - name: CPG2
    vthresh: 0.4
    a: 150.0
    b: 50.0
    ginc: 0.2736
    d: -35.0
    tau: 1.6251
    c: 0.0
    t_reset: 0.3
  - name: left_hip_CPG3
    vthresh: 0.4
    a: 682.8309095405583
    b: 50.0
    ginc: 0.2736
    d: -35.0
    tau: 1.6251
    c: 0.0
    t_reset: 0.3
  - name: left_hip_CPG6
    vthresh: 0.4
    a: 488.1875753270185
    b: 50.0
    ginc: 0.2736
    d: -35.0
    tau: 1.6251
    c: 0.0
    t_reset: 0.3
  - name: left_hip_CPG8
    vthresh: 0.4
    a: 3274.784527994055
    b: 50.0
    ginc: 0.2736
    d: -35.0
    tau: 1.6251
    c: 0.0
    t_reset: 0.3
  - name: left_knee_CPG4
    vthresh: 0.4
    a: 839.0135923517599
    b: 50.0
    ginc: 0.2736
    d: -35.0
    tau: 1.6251
    c: 0.0
    t_reset: 0.3
  - name: left_knee_CPG6
    vthresh: 0.4
    a: 1436.103214060921
    b: 50.0
    ginc: 0.2736
    d: -35.0
    tau: 1.6251
    c: 0.0
    t_reset: 0.3
  - name: left_knee_CPG7
    vthresh: 0.4
    a: 562322.3103055678
    b: 50.0
    ginc: 0.2736
    d: -35.0
    tau: 1.6251
    c: 0.0
    t_reset: 0.3
  - name: left_knee_CPG8
    vthresh: 0.4
    a: 379.15459084420877
    b: 50.0
    ginc: 0.2736
    d: -35.0
    tau: 1.6251
    c: 0.0
    t_reset: 0.3
  - name: right_hip_CPG3
    vthresh: 0.4
    a: 682.8309095405583
    b: 50.0
    ginc: 0.2736
    d: -35.0
    tau: 1.6251
    c: 0.0
    t_reset: 0.3
  - name: right_hip_CPG6
    vthresh: 0.4
    a: 488.1875753270185
    b: 50.0
    ginc: 0.2736
    d: -35.0
    tau: 1.6251
    c: 0.0
    t_reset: 0.3
  - name: right_hip_CPG8
    vthresh: 0.4
    a: 3274.784527994055
    b: 50.0
    ginc: 0.2736
    d: -35.0
    tau: 1.6251
    c: 0.0
    t_reset: 0.3
  - name: right_knee_CPG4
    vthresh: 0.4
    a: 839.0135923517599
    b: 50.0
    ginc: 0.2736
    d: -35.0
    tau: 1.6251
    c: 0.0
    t_reset: 0.3
  - name: right_knee_CPG6
    vthresh: 0.4
    a: 1436.103214060921
    b: 50.0
    ginc: 0.2736
    d: -35.0
    tau: 1.6251
    c: 0.0
    t_reset: 0.3
  - name: right_knee_CPG7
    vthresh: 0.4
    a: 562322.3103055678
    b: 50.0
    ginc: 0.2736
    d: -35.0
    tau: 1.6251
    c: 0.0
    t_reset: 0.3
  - name: right_knee_CPG8
    vthresh: 0.4
    a: 379.15459084420877
    b: 50.0
    ginc: 0.2736
    d: -35.0
    tau: 1.6251
    c: 0.0
    t_reset: 0.3
  connections:
  - source: CPG1
    target: CPG2
    weight: -127181.0
  - source: CPG2
    target: CPG1
    weight: -127181.0
  - source: CPG1
    target: left_hip_CPG3
    weight: -1782885.6440035985
  - source: CPG2
    target: left_hip_CPG6
    weight: -254900.3554811466
  - source: CPG2
    target: left_hip_CPG8
    weight: -22954618.889415305
  - source: CPG1
    target: left_knee_CPG4
    weight: -568974.0258822618
  - source: CPG2
    target: left_knee_CPG6
    weight: -26805.706114672492
  - source: CPG2
    target: left_knee_CPG7
    weight: -7630891.758418978
  - source: CPG2
    target: left_knee_CPG8
    weight: -112822.68558537484
  - source: CPG2
    target: right_hip_CPG3
    weight: -1782885.6440035985
  - source: CPG1
    target: right_hip_CPG6
    weight: -254900.3554811466
  - source: CPG1
    target: right_hip_CPG8
    weight: -22954618.889415305
  - source: CPG2
    target: right_knee_CPG4
    weight: -568974.0258822618
  - source: CPG1
    target: right_knee_CPG6
    weight: -26805.706114672492
  - source: CPG1
    target: right_knee_CPG7
    weight: -7630891.758418978
  - source: CPG1
    target: right_knee_CPG8
    weight: -112822.68558537484
readout:
  joints:
  - name: left_hip
    terms:
      left_hip_CPG3: 16.91880676053286
      left_hip_CPG6: 4.126288927057612
      left_hip_CPG8: -7.509539397126296
    filter:
      fc1: 6.197960042071849
      fc2: 0.5583408183991655
      A: 0.0
      B: 0.0
    range_deg:
    - -20.928330134567297
    - 21.475573962507465
    scale:
      positive: 4.531207144308301
      negative: 3.5057582384176387
    limits_deg:
    - -45.0
    - 45.0
  - name: left_knee
    terms:
      left_knee_CPG4: -33.89372782113118
      left_knee_CPG6: 115.01673692870047
      left_knee_CPG7: 9.771079352089112
      left_knee_CPG8: -57.188931034438646
    filter:
      fc1: 5.160666077245794
      fc2: 4.1761260907194435
      A: 0.0
      B: 0.0
    range_deg:
    - 109.35578508253238
    - 180.34164807010626
    scale:
      positive: 29.77259144916315
      negative: 25.632614657997028
    limits_deg:
    - 60.0
    - 180.0
  - name: right_hip
    terms:
      right_hip_CPG3: 16.91880676053286
      right_hip_CPG6: 4.126288927057612
      right_hip_CPG8: -7.509539397126296
    filter:
      fc1: 6.197960042071849
      fc2: 0.5583408183991655
      A: 0.0
      B: 0.0
    range_deg:
    - -20.928330134567297
    - 21.475573962507465
    scale:
      positive: 3.8626346922144235
      negative: 3.3898565538615006
    limits_deg:
    - -45.0
    - 45.0
  - name: right_knee
    terms:
      right_knee_CPG4: -33.89372782113118
      right_knee_CPG6: 115.01673692870047
      right_knee_CPG7: 9.771079352089112
      right_knee_CPG8: -57.188931034438646
    filter:
      fc1: 5.160666077245794
      fc2: 4.1761260907194435
      A: 0.0
      B: 0.0
    range_deg:
    - 109.35578508253238
    - 180.34164807010626
    scale:
      positive: 33.568261578554136
      negative: 25.13584731956458
    limits_deg:
    - 60.0
    - 180.0
startup:
  policy: warm
  state:
    step: 500
    v:
    - 0.30633614481183535
    - -9.170824467997257
    - -77.24255498048133
    - 0.21507685572824475
    - 0.0
    - -14.021781348777518
    - 0.0
    - 0.0
    - 0.3907053226721165
    - 0.24696255007644508
    - -11.210159588960845
    - -274.2163746438266
    - 0.37322710752499744
    - 0.0
    - 0.0
    - -2.3063116677956494
    g:
    - 3.7555472611349607
    - 0.0
    - 0.0
    - 13.166686303896975
    - 68.51657783025533
    - 0.0
    - 39.41794122649536
    - 88.52636129507249
    - 10.010781653020747
    - 18.4725572777821
    - 0.0
    - 31.849136096991984
    - 22.661733186242543
    - 37.60206603413558
    - 73.86425474874235
    - 0.0
    t_fire:
    - 0.06000000000000004
    - 0.4040000000000003
    - 0.3180000000000002
    - 0.012
    - 0.0
    - 0.32400000000000023
    - 0.0
    - 0.0
    - 0.04000000000000002
    - 0.01
    - 0.34400000000000025
    - 0.06200000000000004
    - 0.014
    - 0.0
    - 0.0
    - 0.34200000000000025
    out:
    - 0
    - 0
    - 0
    - 0
    - 1
    - 0
    - 1
    - 1
    - 0
    - 0
    - 0
    - 0
    - 0
    - 1
    - 1
    - 0
    filter:
      x:
      - -7.228500378266851
      - 31.6578863825357
      - 1.67968983199943
      - 39.75556195050623
      y:
      - -3.0118746507458547
      - 27.090794837347104
      - 3.465229653490616
      - 26.430536996890734
      lasttime:
      - 0.0
      - 0.0
      - 0.018000000000000002
      - 0.0
      tspike:
      - 0.0
      - 0.0
      - 0.01
      - 0.0
inputs:
  delay_ticks: 1
  sensors:
  - name: left_foot
    pulse:
      edge: rising
      threshold: 0.5
      ticks: 2
      amplitude:
        CPG1: 2000.0
  - name: right_foot
    pulse:
      edge: rising
      threshold: 0.5
      ticks: 2
      amplitude:
        CPG2: 2000.0
  - name: left_shin
    pulse:
      edge: falling
      threshold: 0.5
      ticks: 1
      amplitude:
        CPG2: -2000.0
  - name: left_hip_angle
    gain:
      CPG1: 5.0
  - name: right_hip_angle
    gain:
      CPG2: 5.0
  - name: drive
    gain:
      CPG1: 20.0
      CPG2: 20.0
calibration:
  window_s:
  - 0.6666666666666666
  - 2.6667
provenance:
  fixture: tests/data/firmware
  built_by: tests/test_firmware_inputs.py human_with_inputs
