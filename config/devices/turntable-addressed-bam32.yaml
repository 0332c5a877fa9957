# Models an addressed ASCII positioner controller of the kind found on
# precision two-axis stands and rate tables: several controllers share one
# RS-422 line (or a serial-to-Ethernet server), every command starts with
# '@' and the controller's address, the controller acknowledges with ACK
# (0x06) or refuses with NAK (0x15) and an error code, and angles travel as
# 32-bit scaled-binary words in hex (degrees = word * 360 / 2^32, so 0x40000000
# is 90 deg and 360 deg is the word 0). The status is a hex word of flag bits.
# A manual would write it as
#   @<addr>POS A<hhhhhhhh>,B<hhhhhhhh><CR><LF>  ->  @<addr><ACK><CR><LF>
#   @<addr>POS R2<CR><LF>                        ->  @<addr><ACK><alpha>,<beta><CR><LF>
# (docs/protocols.md §5 works through the description of such a manual).
kind: turntable-command-set
name: addressed-bam32
terminators: {send: "\r\n", reply: "\r\n"}
reply_timeout_ms: 300
retries: 2
address: 8
prefix: {send: "@{address}", reply: "@{address}"}
converters:
  angle: {type: binary_angle, bits: 32}   # 8 hex digits; resolution 8.4e-8 deg
  status: {type: hex, digits: 4}
  fault_code: {type: hex, digits: 2}
status_bits: {enabled: 0, moving: 1, in_position: 2, fault: 3, estop: 4, limit: 5, homed: 6}
fault_codes: {1: following error / stall, 2: e-stop, 3: limit, 4: drive fault}
operations:
  enable:        {send: "ENA",                  reply: "\x06"}
  disable:       {send: "DIS",                  reply: "\x06"}
  move:          {send: "POS A{alpha},B{beta}", reply: "\x06"}
  stop:          {send: "STP",                  reply: "\x06"}
  read_encoders: {send: "POS R2",               reply: "\x06{alpha},{beta}"}
  read_status:   {send: "STA",                  reply: "\x06{status},{fault_code}"}
  read_state:    {send: "STA R2",               reply: "\x06{status},{fault_code},{alpha},{beta}"}
  fault_reset:   {send: "CLR",                  reply: "\x06"}
  estop_reset:   {send: "ERS",                  reply: "\x06"}
  home:          {send: "HOM",                  reply: "\x06"}
errors:
  - reply: "\x15{code}"
    text: NAK
    class: refused      # every code but busy: the request was refused
    codes:
      1: unknown command
      2: {text: busy, class: transient}   # asked again after a back-off (transient_retry)
      3: "refused (not enabled, fault or e-stop active, target out of range)"
