kind: block-stream
name: f
encoding: binary
sync: [0x7E]
size: 20
byte_order: big
fields: {a1: {at: 1, type: float32}, a2: {at: 5, type: float32}, a3: {at: 9, type: float32}, status: {at: 13, type: uint8}}
valid: {mask: 0x80}
checksum: {type: crc, width: 32, poly: 0x04C11DB7, init: 0xFFFFFFFF, reflect_in: true, xor_out: 0xFFFFFFFF, at: 16, from: 1, to: 16}
