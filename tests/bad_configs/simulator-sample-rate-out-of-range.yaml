# expect: 4000
# key: hardware.simulator.block.sample_rate_hz
grid:
  alpha: [0, 360, 20]
  beta: [0, 360, 20]
mounting:
  Q:
  - [1, 0, 0]
  - [0, 1, 0]
  - [0, 0, 1]
bounds:
  v_max: [0.005, 0.005, 0.005]
  u_max: {'12': 0.005, '13': 0.005, '23': 0.005}
convention: A1
sigma: 2.0e-05
run: {settle_time_s: 1.0, settle_timeout_s: 60, dwell_s: 4.0, angle_read_interval_s: 0.2,
  max_attempts: 3, g_model: 9.81, order: nearest}
turntable: {deadband_deg: 0.002, retries: 2, response_timeout_s: 2.0}
checks: {accel_spread_max: 0.003, accel_trend_max: 2.0e-05, accel_mean_stability_max: 0.0003,
  min_samples: 200}
hardware:
  backend: simulated
  simulator:
    seed: 7
    time_scale: 100
    modbus: {transport: tcp, port: 0}
    gravity: {g_model: 9.81}
    block: {sample_rate_hz: 5000}
