# test_daemon: unit and integration tests of the service's parts (checks,
# settings, store, control, planning, report, the run's progress line, the
# service's queue requests). Real SQLite files in temp dirs, real Unix sockets.
# Every *_test.cpp in those folders is one of its sources.
set(STANDCAL_DAEMON_TEST_SOURCES ${CMAKE_CURRENT_LIST_DIR}/run/progress_line_test.cpp)
foreach(part checks settings store control planning report service)
  file(GLOB part_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_LIST_DIR}/${part}/*_test.cpp)
  list(APPEND STANDCAL_DAEMON_TEST_SOURCES ${part_tests})
endforeach()
add_executable(test_daemon ${STANDCAL_DAEMON_TEST_SOURCES})
target_link_libraries(test_daemon PRIVATE standcal_catch_main standcal::service standcal::run standcal::report
  standcal::planning standcal::control standcal::store standcal::checks standcal::settings PkgConfig::SQLITE3)
standcal_discover_tests(test_daemon TEST_PREFIX "daemon: " PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)
target_compile_definitions(test_daemon PRIVATE STANDCAL_SHIPPED_CONFIG_DIR="${CMAKE_SOURCE_DIR}/config")
# `standcal history` / `standcal calibration` are run as the real binary too.
target_compile_definitions(test_daemon PRIVATE STANDCAL_BINARY="$<TARGET_FILE:standcal>")
add_dependencies(test_daemon standcal)
