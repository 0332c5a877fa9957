# A two-axis rotation stage on a controller that speaks PI's General Command
# Set (GCS 2.0): one command carries per-axis arguments, set commands answer
# nothing, errors are read with ERR?, a query of several axes answers one
# line per axis, and the motion status of every axis is one bit-coded word.
#
# Facts from the public manual: Physik Instrumente, C-863.12 Mercury
# Controller User Manual MS249E, version 1.2.1 (GCS commands, §8; error
# codes, §8.7):
#   - a command is "CMD {SP <arguments>} LF"; "MOV 1 10.0" moves axis 1,
#     "MOV 1 17.3 2 2.05" two axes; a line that cannot be executed in part
#     is not executed at all; set commands have no response;
#   - "POS?" answers "<AxisID>=<value>" per axis; in a multi-line reply
#     every line but the last ends with a space before the LF;
#   - single-character commands are sent without a termination character
#     (their answer has one); #5 (0x05) requests the motion status, a
#     bit-coded hexadecimal number: 1 first axis in motion, 2 second axis,
#     0 all motion complete;
#   - ONT? answers whether an axis is on target (1) or not (0), SVO sets and
#     SVO? reads servo mode, STP stops all axes, FRF starts a reference move;
#   - ERR? answers the error code, 0 for no error: 1 parameter syntax
#     error, 2 unknown command, 5 unallowable move attempted on
#     unreferenced axis or with servo off, 7 position out of limits, 10
#     controller was stopped by command, 15 invalid axis identifier.
#
# The axis identifiers are the controller's (`axes`); for a rotation stage
# the position unit is set to degrees on the controller.
kind: turntable-command-set
name: pi-gcs
terminators: {send: "\n", reply: "\n"}
reply_timeout_ms: 500
retries: 1
axes: {alpha: "1", beta: "2"}
converters:
  angle: {type: decimal, decimals: 6}
  motion: {type: hex}        # #5's bit-coded answer
  flag: {type: integer}      # ONT? / SVO? per axis: 0 or 1
bits:
  alpha_moving: {word: motion, bit: 0, axis: alpha}
  beta_moving: {word: motion, bit: 1, axis: beta}
status_flags:
  enabled: all(alpha.servo.0, beta.servo.0)
  moving: any(alpha_moving, beta_moving)
  in_position: all(alpha.ont.0, beta.ont.0)
operations:
  enable:
    each_axis: true
    send: "SVO {axis} 1"
    silent: true
    check_errors: true
  disable:
    each_axis: true
    send: "SVO {axis} 0"
    silent: true
  move:
    each_axis: true
    send: "MOV {axis} {angle}"
    silent: true
    check_errors: true
  stop: {send: "STP", silent: true}   # no error check: a stop must get through whatever else fails
  read_encoders: {send: "POS? 1 2", reply: ["1={alpha} ", "2={beta}"]}
  read_status:
    - {send: "\x05", terminate: false, reply: "{status.motion:motion}"}
    - {send: "ONT? 1 2", reply: ["1={status.alpha.ont:flag} ", "2={status.beta.ont:flag}"]}
    - {send: "SVO? 1 2", reply: ["1={status.alpha.servo:flag} ", "2={status.beta.servo:flag}"]}
  home:
    each_axis: true
    send: "FRF {axis}"
    silent: true
    check_errors: true
error_queue:
  send: "ERR?"
  reply: "{code}"
  empty: 0
  text: GCS error
  class: refused
  codes:
    1: parameter syntax error
    2: unknown command
    5: unallowable move attempted on unreferenced axis, or move attempted with servo off
    7: position out of limits
    10: {text: controller was stopped by command, class: ignore}   # expected after STP
    15: invalid axis identifier
