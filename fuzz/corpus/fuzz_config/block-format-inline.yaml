block:
  serial: {device: /dev/ttyUSB1}
  scale: 2.0e-6
  format:
    name: inline24
    encoding: binary
    sync: [0xAA, 0x55]
    length: {at: 2, type: uint8, adds: 5, min: 19, max: 64}
    byte_order: big
    fields:
      counter: {at: 3, type: uint16}
      a1: {at: 5, type: int24}
      a2: {at: 8, type: int24}
      a3: {at: 11, type: int24}
      status: {at: 16, type: uint8}
    valid: {mask: 1}
    checksum: {type: crc, preset: CRC-16/MODBUS, at: -2, from: 2, to: -2, byte_order: little}
