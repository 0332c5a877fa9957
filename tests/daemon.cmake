# test_daemon: unit and integration tests of the daemon parts (position checks,
# run store, control socket, systemd notifier, report writers). Real SQLite
# files in temp dirs, real Unix sockets.
#
# The parts under test are compiled into their own static library rather than
# linked from standcal_daemon, so these tests build and run even while other
# parts of standcal_daemon (run loop, CLI commands) are half-written; they only
# need the header-only driver types (result.hpp, turntable.hpp, …) and config.
set(STANDCAL_DAEMON_PARTS
  position_checks.cpp run_store.cpp sha256.cpp control_protocol.cpp control_socket.cpp
  notifier.cpp report.cpp report_svg.cpp)
list(TRANSFORM STANDCAL_DAEMON_PARTS PREPEND ${CMAKE_SOURCE_DIR}/daemon/src/)
add_library(standcal_daemon_parts STATIC ${STANDCAL_DAEMON_PARTS})
target_include_directories(standcal_daemon_parts PUBLIC
  ${CMAKE_SOURCE_DIR}/daemon/include ${CMAKE_SOURCE_DIR}/drivers/include)
target_link_libraries(standcal_daemon_parts PUBLIC standcal::config yaml-cpp
  PkgConfig::SQLITE3 PkgConfig::SYSTEMD Threads::Threads)

file(GLOB STANDCAL_DAEMON_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_LIST_DIR}/daemon_*.cpp)
add_executable(test_daemon ${STANDCAL_DAEMON_TEST_SOURCES})
target_link_libraries(test_daemon PRIVATE standcal_catch_main standcal_daemon_parts
  PkgConfig::SQLITE3)
catch_discover_tests(test_daemon TEST_PREFIX "daemon: " PROPERTIES TIMEOUT 120)
