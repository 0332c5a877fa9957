# Models a SCPI-style motion controller on a TCP socket (or USB-TMC/GPIB
# behind a gateway): colon-separated commands, newline-terminated, angles in
# decimal degrees, set commands confirmed with *OPC? (answered "1"), the
# status as named tokens (ENA, MOV, INP, FLT, EST, LIM, HOM) and errors as
#   ERR <code>,"<text>"
# e.g. ":POS:A 12.50000;:POS:B 30.00000;:MOVE;*OPC?" -> "1",
#      ":POS?" -> "12.49998,30.00001", ":STAT?" -> "ENA,INP;0".
kind: turntable-command-set
name: scpi-decimal
terminators: {send: "\n", reply: "\n"}
reply_timeout_ms: 500
retries: 2
converters:
  angle: {type: decimal, decimals: 5}     # resolution 1e-5 deg
  status:
    type: tokens
    separator: ","
    tokens: {enabled: ENA, moving: MOV, in_position: INP, fault: FLT, estop: EST, limit: LIM, homed: HOM}
    ignore: [IDLE]
fault_codes: {1: following error / stall, 2: e-stop, 3: limit, 4: drive fault}
operations:
  enable:        {send: ":OUTP ON;*OPC?",                           reply: "1"}
  disable:       {send: ":OUTP OFF;*OPC?",                          reply: "1"}
  move:          {send: ":POS:A {alpha};:POS:B {beta};:MOVE;*OPC?", reply: "1"}
  stop:          {send: ":STOP;*OPC?",                              reply: "1"}
  read_encoders: {send: ":POS?",                                    reply: "{alpha},{beta}"}
  read_status:   {send: ":STAT?",                                   reply: "{status};{fault_code}"}
  fault_reset:   {send: ":FAUL:CLE;*OPC?",                          reply: "1"}
  estop_reset:   {send: ":EST:CLE;*OPC?",                           reply: "1"}
  home:          {send: ":HOME;*OPC?",                              reply: "1"}
errors:
  - reply: "ERR {code},\"{text}\""
    text: SCPI error
    codes: {-113: undefined header, -221: settings conflict}
