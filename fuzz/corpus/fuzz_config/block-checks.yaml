block:
  serial: {device: "usb:0403:6001:FT12345", transport: termios, baud: 921600, parity: N, data_bits: 8, stop_bits: 1}
  unit: g
  scale: 1.0e-7
  sample_rate_hz: 200
  max_read_bytes: 4096
checks:
  angle_spread_max_deg: 0.001
  min_angle_samples: 5
  accel_spread_max: 1e-4
  min_samples: 200
  transient_max_fraction: 0.5
  transient_step_fraction: 0.02
  trend_significance_sigma: 3
