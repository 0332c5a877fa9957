# A bad block description for tests/bad_configs/block-format-fields-overlap.yaml:
# a2 starts inside a1 (bytes 4..7 and 6..9).
kind: block-stream
name: overlapping
encoding: binary
sync: [0xA5, 0x5A]
size: 16
byte_order: little
fields:
  a1: {at: 4, type: int32}
  a2: {at: 6, type: int32}
  a3: {at: 10, type: int32}
checksum: {type: none}
