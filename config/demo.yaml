# A full simulated calibration (the README's main command): the built-in
# simulator (standsim) is started as a child process and driven over loopback
# Modbus TCP and a pty for the block, exactly like hardware.
grid:
  alpha: [0, 360, 1]
  beta: [0, 360, 1]
mounting:
  Q: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
bounds:                       # a priori bounds (MODEL.md §4; docs/estimator.md §The envelope)
  v_max: [0.005, 0.005, 0.005]        # |κ|, |Δα − α*|, |ε|, rad: admissibility
  u_max: {"12": 0.005, "13": 0.005, "23": 0.005}   # mounting angles |θ3|, |θ2|, |θ1|: admissibility
  scale_max: 0.1                      # |scale errors| (not used by the plan; the envelope)
  misalignment_max: 0.05              # |Γ21|, |Γ31|, |Γ32|, rad
  bias_max: 0.1                       # |biases|, fractions of ĝ
convention: A1
# Bound on the error of each averaged reading after the checks, fractions of ĝ:
# white noise of the mean (~3e-6 g for 1000 samples of 1e-4 g) plus what the
# checks let pass (a slow drift, the tail of a warm-up), with margin. (The fine
# stage works on the exact model, so the linearisation adds only its bounded
# remainder, < 0.001 σ: docs/estimator.md.) Every run tests this number on its
# own data: the report's consistency ratio sigma_min / sigma must be ≤ 1.
sigma: 2.0e-5

run:
  settle_time_s: 2.0
  settle_timeout_s: 60
  dwell_s: 10.0
  angle_read_interval_s: 0.2
  max_attempts: 3
  g_model: 9.81               # ĝ in the block's unit (m/s²), as the simulator's gravity.g_model
  order: nearest
  block_serial: SIM-0001

turntable:
  deadband_deg: 0.002
  retries: 2
  response_timeout_s: 2.0

checks:                       # accelerometer limits in m/s²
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
    block:
      drift: [1.0e-9, -1.0e-9, 1.0e-9]   # m/s² per s: negligible over a run
      warmup: {amplitude: [2.0e-3, -1.5e-3, 3.0e-3], tau_s: 2.0}
