# A two-axis positioner on an instrument-style controller that follows
# SCPI and IEEE 488.2 (LAN or GPIB): set commands answer nothing, errors
# wait in the error queue for SYSTem:ERRor?, a move is an overlapped
# command whose end *OPC? reports, numbers come back in NR3 form.
#
# Facts from the public standards and manuals:
#   - SCPI Consortium, "Standard Commands for Programmable Instruments"
#     (SCPI-99), Vol. 1: SYSTem:ERRor? answers <code>,"<description>" and
#     0,"No error" when the queue is empty (oldest error first); codes -100
#     to -199 are command errors, -200 to -299 execution errors (-221
#     settings conflict, -222 data out of range), -300 to -399
#     device-specific errors, positive codes are the device's own; numeric
#     suffixes select one of several instances of a node (":POS1", ":POS2");
#     STATus:OPERation:CONDition? answers the operation condition register,
#     whose bits 8 to 12 are device-defined.
#   - IEEE Std 488.2-1992: *OPC? answers "1" once all pending (overlapped)
#     operations are complete; NR3 is the exponent form "+1.23456789E+02".
#   - Examples of the error queue on real instruments: Keithley 2260B manual,
#     "SYSTem:ERRor? ... -100, "Command error""; Rohde & Schwarz FSV manual,
#     "error numbers -100 ... -399 or positive ... entered into the error queue".
#   - The positioner subsystem follows the turntable controller of the
#     Franconia FC 02 manual (MA_FC02 Rev 2.1: POS[:X]:ANGL <NRf> moves the
#     turntable to the programmed position in degrees, on inquiry the
#     actual position is reported), with a numeric suffix per axis.
# What is this file's own (a device would define it in its manual): the
# device-defined condition bits 8-12 and the positive error codes below.
kind: turntable-command-set
name: scpi-nr3
terminators: {send: "\n", reply: "\n"}
reply_timeout_ms: 1000
retries: 2
axes: {alpha: "1", beta: "2"}
converters:
  angle: {type: nr3, decimals: 8}     # "+1.23456789E+02": resolution 1e-6 deg at 360
  register: {type: integer}           # a condition register, NR1
bits:
  alpha_moving: {bit: 8, axis: alpha}     # device-defined bits of STAT:OPER:COND
  beta_moving: {bit: 9, axis: beta}
  alpha_settled: {bit: 10, axis: alpha}
  beta_settled: {bit: 11, axis: beta}
  drive_fault: {bit: 12}
status_flags:
  enabled: output.0
  moving: any(alpha_moving, beta_moving)
  in_position: all(alpha_settled, beta_settled)
  fault: drive_fault
operations:
  enable: {send: ":OUTP ON", silent: true, check_errors: true}
  disable: {send: ":OUTP OFF", silent: true, check_errors: true}
  move:
    - {each_axis: true, send: ":POS{axis}:ANGL {angle}", silent: true}
    - {send: ":POS:MOVE", silent: true, check_errors: true}
    - {send: "*OPC?", reply: "1", await_motion: true, timeout_ms: 120000}
  stop: {send: ":POS:STOP", silent: true}   # no error check: a stop must get through whatever else fails
  read_encoders: {each_axis: true, send: ":POS{axis}:ANGL?", reply: "{angle}"}
  read_status:
    - {send: ":STAT:OPER:COND?", reply: "{status:register}"}
    - {send: ":OUTP?", reply: "{status.output:register}"}
  fault_reset: {send: ":POS:CLE", silent: true, check_errors: true}
error_queue:
  send: "SYST:ERR?"
  reply: "{code},\"{text}\""
  empty: 0
  text: SCPI error
  class: refused
  codes:
    -100: command error
    -221: settings conflict
    -222: {text: data out of range, class: refused}
    -350: queue overflow
    -300: {text: device-specific error, class: fatal}
    100: {text: axis busy, class: transient}
    101: {text: drive fault, class: refused}
