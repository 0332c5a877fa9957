# The original standcal block frame (docs/protocols.md §2), the built-in
# default of block.format ("standcal-22"): 22 bytes, sync A5 5A, a 32-bit
# sample counter, three int32 accelerometer channels in counts, the
# temperature in 0.01 degC, CRC-16/CCITT-FALSE over bytes 2..19, all
# little-endian. This file is the same description written out (a test
# checks that it equals the built-in one); copy it to describe a similar block.
kind: block-stream
name: standcal-22
encoding: binary
sync: [0xA5, 0x5A]
size: 22
byte_order: little
fields:
  counter:     {at: 2, type: uint32}
  a1:          {at: 6, type: int32}
  a2:          {at: 10, type: int32}
  a3:          {at: 14, type: int32}
  temperature: {at: 18, type: int16, scale: 0.01}
counter_bits: 32
checksum: {type: crc, preset: CRC-16/CCITT-FALSE, at: 20, from: 2, to: 20}
