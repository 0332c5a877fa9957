# Three blocks on the fixture at once (docs/configuration.md, "Several blocks"):
# the stand and its errors are shared, each block has its own serial, mounting
# and stream. `standcal plan --config config/demo-blocks.yaml --out DIR` gives
# their shared plan; `standcal run` of this file measures one block in this
# version and refuses it before storing anything. Otherwise as config/demo.yaml.
grid:
  alpha: [0, 360, 1]
  beta: [0, 360, 1]
bounds:                       # a priori bounds (MODEL.md §4; docs/estimator.md §The envelope)
  v_max: [0.005, 0.005, 0.005]        # the stand's |κ|, |Δα − α*|, |ε|, rad: admissibility
  u_max: {"12": 0.005, "13": 0.005, "23": 0.005}   # every block's mounting angles, unless its entry says
  scale_max: 0.1
  misalignment_max: 0.05
  bias_max: 0.1
convention: A1
sigma: 2.0e-5

blocks:
  - serial: SIM-0001
    mounting: {Q: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}     # the identity
  - serial: SIM-0002
    mounting: {Q: [[0, 1, 0], [0, 0, 1], [1, 0, 0]]}     # its axes permuted
  - serial: SIM-0003
    mounting: {Q: [[0, 1, 0], [-1, 0, 0], [0, 0, 1]]}    # 90° about z
    bounds: {bias_max: 0.05}                            # its own envelope

run:
  settle_time_s: 2.0
  settle_timeout_s: 60
  dwell_s: 10.0
  angle_read_interval_s: 0.2
  max_attempts: 3
  g_model: 9.81
  order: nearest

turntable:
  deadband_deg: 0.002
  retries: 2
  response_timeout_s: 2.0

checks:
  accel_spread_max: 3.0e-3
  accel_trend_max: 2.0e-5
  accel_mean_stability_max: 3.0e-4
  min_samples: 200

hardware:
  backend: simulated
  simulator:
    seed: 7
    time_scale: 100
    modbus: {transport: tcp, port: 0}
    blocks:                   # one simulated block per blocks: entry, in the same order
      - {Q: [[1, 0, 0], [0, 1, 0], [0, 0, 1]], drift: [1.0e-9, -1.0e-9, 1.0e-9]}
      - {Q: [[0, 1, 0], [0, 0, 1], [1, 0, 0]], drift: [1.0e-9, -1.0e-9, 1.0e-9]}
      - {Q: [[0, 1, 0], [-1, 0, 0], [0, 0, 1]], drift: [1.0e-9, -1.0e-9, 1.0e-9]}
