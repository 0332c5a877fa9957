# A two-axis rotary positioner driven by a controller that speaks Zaber's
# ASCII protocol: one command per axis, every reply carrying that axis's
# state, rejections answered inline with a reason word.
#
# Facts from the public protocol documentation (the values below follow it;
# nothing else is assumed about a product):
#   - Zaber, "Zaber's ASCII Protocol" (S. Hunt, 2022-07-13),
#     https://www.zaber.com/articles/ascii-protocol :
#     commands start with '/', then the device address, the axis number, the
#     command and its parameters, and end with a newline
#     ("/1 system reset"); replies start with '@' and read
#     "@01 0 OK IDLE -- 0": the 2-digit device address, the axis number (0
#     for the whole device), OK or RJ (rejected), BUSY while the axis moves
#     or IDLE, the highest warning flag ("--" for none), the data.
#   - Zaber ASCII Protocol Manual (firmware 6.06 and up), Zaber
#     Technologies 2014, https://www.zaber.com/wiki/Manuals/ASCII_Protocol_Manual :
#     "move abs <data>", "get pos", "stop", "home", "warnings clear"; replies
#     end with CR LF, commands may end with CR, LF or both; a rejected
#     command carries its reason as data (AGAIN: cannot be processed now,
#     send it again; BADDATA, BADCOMMAND, BADAXIS, ...); warning flags
#     starting with F are faults (FF critical system error, FS stalled and
#     stopped, FD driver disabled), the others warnings and notes.
#
# Positions are microsteps: `converters.angle.scale` is the stage's
# microsteps per degree. 10000 (0.0001 deg a microstep) is this file's
# example value; set it from your stage's datasheet. The device address and
# the axis numbers are the controller's (`address`, `axes`).
kind: turntable-command-set
name: zaber-ascii
terminators: {send: "\n", reply: "\r\n"}
reply_timeout_ms: 500
retries: 2
address: 1
axes: {alpha: 1, beta: 2}
transient_retry: {attempts: 6, initial_ms: 50, max_ms: 800}   # AGAIN: asked again after a back-off
converters:
  angle: {type: integer, signed: true, scale: 10000}   # microsteps per degree (example value)
  device: {type: integer, digits: 2}                   # the reply's "@01"
  motion: {type: tokens, tokens: {moving: BUSY}, none: IDLE}
  warning: {type: tokens, tokens: {fault: [FF, FS, FD]}, none: "--", unknown: ignore}
  word: {type: text}
# The status of each axis is in every reply to "get pos" about that axis.
status_flags:
  moving: any(alpha.motion.moving, beta.motion.moving)
  fault: any(alpha.warning.fault, beta.warning.fault)
operations:
  move:
    each_axis: true
    send: "/{address} {axis} move abs {angle}"
    reply: "@{address:device} {axis} OK {ignore:motion} {ignore:warning} {ignore:integer}"
  stop:
    send: "/{address} stop"
    reply: "@{address:device} 0 OK {ignore:motion} {ignore:warning} {ignore:integer}"
  read_encoders:
    each_axis: true
    send: "/{address} {axis} get pos"
    reply: "@{address:device} {axis} OK {ignore:motion} {ignore:warning} {angle}"
  read_status:
    each_axis: true
    send: "/{address} {axis} get pos"
    reply: "@{address:device} {axis} OK {status.motion:motion} {status.warning:warning} {ignore:integer}"
  read_state:
    each_axis: true
    send: "/{address} {axis} get pos"
    reply: "@{address:device} {axis} OK {status.motion:motion} {status.warning:warning} {angle}"
  fault_reset:
    send: "/{address} warnings clear"
    reply: "@{address:device} 0 OK {ignore:motion} {ignore:warning} {ignore:word}"
  home:
    send: "/{address} home"
    reply: "@{address:device} 0 OK {ignore:motion} {ignore:warning} {ignore:integer}"
errors:
  - reply: "@{address:device} {ignore:integer} RJ {ignore:motion} {ignore:warning} AGAIN"
    text: "rejected: AGAIN (cannot be processed now)"
    class: transient
  - reply: "@{address:device} {ignore:integer} RJ {ignore:motion} {ignore:warning} {text}"
    text: rejected
    class: refused
