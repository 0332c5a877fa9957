# standcal::drivers — turntable (Modbus TCP/RTU via libmodbus, or a command set
# described in YAML over TCP or serial) and accelerometer block (a stream
# described in YAML, via termios or libserialport). docs/protocols.md.
# src/command/: the described command sets (docs/protocols.md §5).
add_library(standcal_drivers
  src/checksum.cpp
  src/description_file.cpp
  src/line_regex.cpp
  src/block_format.cpp
  src/arrival_gap_detector.cpp
  src/stream_parser.cpp
  src/sample_encoder.cpp
  src/block_frame.cpp
  src/termios_transport.cpp
  src/libserialport_transport.cpp
  src/serial_block.cpp
  src/sample_buffer.cpp
  src/block_reader.cpp
  src/port_lock.cpp
  src/serial_options.cpp
  src/tcp_transport.cpp
  src/status_bits.cpp
  src/register_map.cpp
  src/io_stats_recorder.cpp
  src/reconnect_backoff.cpp
  src/motion_supervisor.cpp
  src/supervised_turntable.cpp
  src/value_converter.cpp
  src/command/command_template.cpp
  src/command/status_expression.cpp
  src/command/command_set.cpp
  src/command/command_set_loader.cpp
  src/turntable_options.cpp
  src/modbus_axis_controller.cpp
  src/modbus_turntable.cpp
  src/command/command_link.cpp
  src/command/command_axis_controller.cpp
  src/command/command_turntable.cpp
  src/factory.cpp
)
add_library(standcal::drivers ALIAS standcal_drivers)
target_include_directories(standcal_drivers PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> PRIVATE src)
target_link_libraries(standcal_drivers PUBLIC standcal::common standcal::config
  PRIVATE PkgConfig::MODBUS PkgConfig::SERIALPORT spdlog::spdlog fmt::fmt Threads::Threads)
