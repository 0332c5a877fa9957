# A calibration on a stand driven through a vendor command set, with a block
# that frames its samples its own way — both described in YAML, no C++
# (docs/protocols.md §4-6, docs/daemon.md "Command-set stands and block
# formats"). As shipped it runs on the simulator: standsim is started as a
# child and serves the SAME two descriptions (its `command:` and block.format
# are filled from turntable.command.description and block.format), over
# loopback TCP for the commands and a pty for the block.
#
# For the real stand and block change three things:
#   hardware: {backend: real}
#   turntable.command: transport tcp with tcp: {host, port} of the controller
#     (or a serial-to-Ethernet server), or transport serial with
#     serial: {device: /dev/ttyUSB0, baud: 9600, ...}
#   block: serial: {device: /dev/serial/by-id/...}, scale and sample_rate_hz
#     of the real block (here they come from hardware.simulator.block)
# Relative description paths are taken from this file's folder.
grid:
  alpha: [0, 360, 1]
  beta: [0, 360, 1]
mounting:
  Q: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
bounds:
  v_max: [0.005, 0.005, 0.005]
  u_max: {"12": 0.005, "13": 0.005, "23": 0.005}
  scale_max: 0.1
  misalignment_max: 0.05
  bias_max: 0.1
convention: A1
sigma: 2.0e-5

run:
  settle_time_s: 2.0
  settle_timeout_s: 60
  dwell_s: 10.0
  angle_read_interval_s: 0.2
  max_attempts: 3
  g_model: 9.81
  order: nearest
  block_serial: SIM-0002

turntable:
  protocol: command
  deadband_deg: 0.002
  retries: 2
  command:
    # '@8POS A<hex>,B<hex>' with 32-bit binary angles, ACK/NAK replies.
    description: devices/turntable-addressed-bam32.yaml
    address: 8
    transport: tcp
    tcp: {host: 192.0.2.10, port: 4001}   # the controller (ignored by the simulator)

block:
  # Length-prefixed frames, sync AA 55, 16-bit counter, 24-bit channels,
  # CRC-16/MODBUS. Other shipped formats: standcal-22 (built in, the default),
  # devices/block-ascii-nmea-mg.yaml.
  format: devices/block-binary24-crc16modbus.yaml

checks:
  accel_spread_max: 3.0e-3
  accel_trend_max: 2.0e-5
  accel_mean_stability_max: 3.0e-4
  min_samples: 200

hardware:
  backend: simulated
  simulator:
    seed: 11
    time_scale: 100
    modbus: {transport: tcp, port: 0}   # standsim's control port (fault knobs)
    block:
      scale: 2.0e-6                      # m/s^2 per count: 24-bit channels hold +-16.7 m/s^2
      drift: [1.0e-9, -1.0e-9, 1.0e-9]
      warmup: {amplitude: [2.0e-3, -1.5e-3, 3.0e-3], tau_s: 2.0}
