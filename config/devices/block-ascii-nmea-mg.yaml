# Models a block that prints its samples as NMEA-0183-style ASCII lines, as
# many low-cost accelerometer modules and data loggers do:
#   $ACC,+12.3456,-3.2100,+981.1234,+24.5000*5C<CR><LF>
# three accelerations in mg (1e-3 g, standard gravity: block.scale
# 9.80665e-3 m/s^2 per mg), the temperature in degC, and the XOR of the bytes
# between '$' and '*' as two hex digits. There is no sample counter: missing
# samples are found from arrival times against block.sample_rate_hz
# (docs/protocols.md §4, "Blocks without a counter").
kind: block-stream
name: ascii-nmea-mg
encoding: lines
terminator: "\r\n"
prefix: "$ACC,"
delimiter: ","
columns: 4
max_line: 96
fields:
  a1: 1
  a2: 2
  a3: 3
  temperature: 4
checksum: {type: xor8, separator: "*", from: 1}
decimals: 4
plus_sign: true
