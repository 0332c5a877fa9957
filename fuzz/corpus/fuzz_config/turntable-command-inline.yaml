turntable:
  protocol: command
  deadband_deg: 0.001
  command:
    transport: tcp
    tcp: {host: 127.0.0.1, port: 4001}
    address: 3
    description:
      name: inline
      terminators: {send: "\r\n", reply: "\r\n"}
      prefix: {send: "@{address}", reply: "@{address}"}
      converters: {angle: {type: binary_angle, bits: 32}, status: {type: hex, digits: 4}}
      operations:
        move: {send: "POS A{alpha},B{beta}", reply: "\x06"}
        stop: {send: STP, reply: "\x06"}
        read_encoders: {send: POS R2, reply: "\x06{alpha},{beta}"}
        read_status: {send: STA, reply: "\x06{status}"}
      errors: [{reply: "\x15{code}", text: NAK}]
