# /etc/standcal/standcal.yaml — the systemd service's configuration (example for
# real hardware). Every key is documented in docs/estimator.md (plan),
# docs/protocols.md (turntable, block), docs/daemon.md (run, checks, store,
# control, queue). For a simulated run see config/demo.yaml.
grid:
  alpha: [0, 360, 1]
  beta: [0, 360, 1]
mounting:
  Q: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
bounds:
  v_max: [0.01, 0.01, 0.01]
  u_max: {"12": 0.01, "13": 0.01, "23": 0.01}
convention: A1
sigma: 2.0e-5

run:
  settle_time_s: 5
  settle_timeout_s: 120
  dwell_s: 60
  angle_read_interval_s: 0.5
  max_attempts: 3
  # After estimation, a residual larger than sigma allows means a measurement
  # passed its checks while wrong: its position is measured again (up to this
  # many times) before the run fails as inconsistent.
  consistency_remeasure: 5
  # Block settle after each move (docs/daemon.md): accelerometers often show a
  # decaying transient after the stand moves that passes every per-position
  # check yet biases the mean by a few σ. Drop data for several time constants,
  # then wait until two consecutive 5 s window means agree to 0.25 σ.
  block_settle_min_s: 30
  block_settle_window_s: 5
  block_settle_max_change_sigma: 0.25
  block_settle_timeout_s: 300
  g_model: 9.81562            # local gravity, m/s² (the block's unit)
  block_serial: CHANGE-ME
  stand: CHANGE-ME

hardware:
  backend: real

turntable:
  transport: tcp
  tcp: {host: 127.0.0.1, port: 502, unit_id: 1}    # set to the controller's address
  deadband_deg: 0.002
  retries: 2
  response_timeout_s: 2.0

block:
  serial:
    device: usb:0403:6001      # USB VID:PID[:serial] survives ttyUSB renumbering
    baud: 115200
  unit: m/s2
  scale: 1.0e-6
  sample_rate_hz: 100

checks:
  accel_spread_max: 3.0e-3
  accel_trend_max: 2.0e-5
  accel_mean_stability_max: 3.0e-4

store:
  data_dir: /var/lib/standcal/runs

control:
  socket_path: /run/standcal/control.sock
  group: standcal

# The run queue (docs/daemon.md §7). With an empty queue the service runs
# this file's calibration at start; `standcal submit --config FILE
# [--repeat N]` queues more, run one after another unattended.
queue:
  run_at_start: true
  stop_on_failure: false   # true: a failed run pauses the queue
