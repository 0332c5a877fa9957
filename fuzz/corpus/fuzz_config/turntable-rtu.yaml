turntable:
  transport: rtu
  rtu: {device: /dev/ttyS3, baud: 19200, parity: E, stop_bits: 2, slave_id: 7, rs485: true}
  response_timeout_s: 3.5
  deadband_deg: 0.002
  retries: 4
  reconnect: {initial_ms: 100, max_ms: 5000, attempts: 10}
  registers:
    alpha_target: {address: 20, type: float32, word_order: little, scale: 1, offset: 0}
    beta_target: {address: 22, type: int16, scale: 100}
    command: {address: 0, codes: {enable: 11, move: 13}}
    status: {address: 1, bits: {enabled: 0, moving: 1, homed: -1}}
    fault_code: {address: 30}
