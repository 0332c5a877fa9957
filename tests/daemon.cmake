# test_daemon: unit and integration tests of the daemon parts (position checks,
# run store, control socket, systemd notifier, report writers). Real SQLite
# files in temp dirs, real Unix sockets.
file(GLOB STANDCAL_DAEMON_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_LIST_DIR}/daemon_*.cpp)
add_executable(test_daemon ${STANDCAL_DAEMON_TEST_SOURCES})
target_link_libraries(test_daemon PRIVATE standcal_catch_main standcal::service PkgConfig::SQLITE3)
standcal_discover_tests(test_daemon TEST_PREFIX "daemon: " PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)
target_compile_definitions(test_daemon PRIVATE STANDCAL_SHIPPED_CONFIG_DIR="${CMAKE_SOURCE_DIR}/config")
# `standcal history` / `standcal calibration` are run as the real binary too.
target_compile_definitions(test_daemon PRIVATE STANDCAL_BINARY="$<TARGET_FILE:standcal>")
add_dependencies(test_daemon standcal)
