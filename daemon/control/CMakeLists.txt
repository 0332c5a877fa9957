# standcal::control — talking to a running service: the control socket
# (server thread, status board, command queue, client), its line protocol, and
# systemd notification (docs/architecture.md).
add_library(standcal_control
  src/control_protocol.cpp
  src/control_socket.cpp
  src/notifier.cpp
)
add_library(standcal::control ALIAS standcal_control)
target_include_directories(standcal_control PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(standcal_control PUBLIC standcal::settings standcal::drivers standcal::common Threads::Threads
  PRIVATE PkgConfig::SYSTEMD nlohmann_json::nlohmann_json)
