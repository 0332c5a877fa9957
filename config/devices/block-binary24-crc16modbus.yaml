# Models a block with a 24-bit sigma-delta ADC per axis that frames its
# samples with a length byte and protects them with CRC-16/MODBUS (as many
# RS-485 sensor heads do): sync AA 55, a length byte (the bytes from the
# counter to the status byte, 14 here), a 16-bit sample counter that wraps at
# 65536, three int24 channels, the temperature in 1/256 degC, a status byte
# whose bit 0 says the sample is valid (an ADC overrange or a self-test clears
# it), then the CRC of bytes 2 .. end-3, low byte first. Multi-byte fields are
# big-endian. Frames of up to 64 bytes are accepted (a later firmware may
# append fields after the status byte). With block.scale 2e-6 m/s^2 per count
# the channels hold +-16.7 m/s^2.
kind: block-stream
name: binary24-crc16modbus
encoding: binary
sync: [0xAA, 0x55]
length: {at: 2, type: uint8, adds: 5, min: 19, max: 64}
byte_order: big
fields:
  counter:     {at: 3, type: uint16}
  a1:          {at: 5, type: int24}
  a2:          {at: 8, type: int24}
  a3:          {at: 11, type: int24}
  temperature: {at: 14, type: int16, scale: 0.00390625}
  status:      {at: 16, type: uint8}
counter_bits: 16
valid: {mask: 0x01, value: 0x01}
checksum: {type: crc, preset: CRC-16/MODBUS, at: -2, from: 2, to: -2, byte_order: little}
