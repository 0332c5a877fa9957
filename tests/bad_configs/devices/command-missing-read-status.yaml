kind: turntable-command-set
name: no-read-status
terminators: {send: "\r", reply: "\r\n"}
axes: {alpha: 1, beta: 2}
converters:
  angle: {type: decimal, decimals: 5, plus_sign: true}
  status: {type: hex, digits: 4}
status_flags:
  moving: any(0, 1)
operations:
  move: {each_axis: true, send: "MA {axis} {angle}", reply: "OK"}
  stop: {send: "ST", reply: "OK"}
  read_encoders: {each_axis: true, send: "PA {axis}", reply: "PA{axis}={angle}"}
