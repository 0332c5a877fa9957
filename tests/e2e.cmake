# End-to-end: the `standcal` binary against `standsim` (started by standcal as
# its child) over loopback Modbus TCP / RTU on a pty and the block pty.
# The run loop's policies are tested in-process (runloop.cmake); these keep
# the wire: whole runs over TCP, RTU and ptys, signals, the control socket,
# systemd notification, the file system. They are timing-sensitive (the
# simulator runs 100–200× faster than real time), hence RUN_SERIAL.
file(GLOB E2E_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_LIST_DIR}/e2e/*_test.cpp)
list(FILTER E2E_TEST_SOURCES EXCLUDE REGEX "/bad_config_test\\.cpp$")
add_executable(test_e2e ${E2E_TEST_SOURCES})
target_link_libraries(test_e2e PRIVATE standcal_catch_main standcal::service standcal::hardware standcal::run yaml-cpp)
# One joint-plan cache shared by every run of the suite (e2e_util.hpp).
set(STANDCAL_TEST_PLAN_CACHE ${CMAKE_BINARY_DIR}/test-plan-cache)
target_compile_definitions(test_e2e PRIVATE
  STANDCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  STANDCAL_BINARY="$<TARGET_FILE:standcal>"
  STANDCAL_TEST_PLAN_CACHE="${STANDCAL_TEST_PLAN_CACHE}"
  STANDSIM_BINARY="$<TARGET_FILE:standsim>")
add_dependencies(test_e2e standcal standsim)
standcal_discover_tests(test_e2e TEST_PREFIX "e2e: " PROPERTIES RUN_SERIAL TRUE TIMEOUT 600 SKIP_RETURN_CODE 77)

# Bad configurations refused by the binary (exit 2, one message): no simulator,
# no timing, so not serial.
add_executable(test_e2e_config ${CMAKE_CURRENT_LIST_DIR}/e2e/bad_config_test.cpp)
target_link_libraries(test_e2e_config PRIVATE standcal_catch_main yaml-cpp)
target_compile_definitions(test_e2e_config PRIVATE
  STANDCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  STANDCAL_BINARY="$<TARGET_FILE:standcal>"
  STANDCAL_TEST_PLAN_CACHE="${STANDCAL_TEST_PLAN_CACHE}")
add_dependencies(test_e2e_config standcal)
standcal_discover_tests(test_e2e_config TEST_PREFIX "e2e: " PROPERTIES TIMEOUT 300)

# systemd-analyze verify on the units (verify_unit.sh exits 77, a reported
# skip, where systemd-analyze is missing).
add_test(NAME "e2e: systemd unit passes systemd-analyze verify"
         COMMAND ${CMAKE_CURRENT_LIST_DIR}/e2e/verify_unit.sh ${CMAKE_SOURCE_DIR}/systemd/standcal.service $<TARGET_FILE:standcal>)
set_tests_properties("e2e: systemd unit passes systemd-analyze verify" PROPERTIES SKIP_RETURN_CODE 77)

# Data directory made unwritable mid-run (a shell test: it needs another user
# when run as root; skipped, exit 77, when that is impossible).
add_test(NAME "e2e: data directory unwritable mid-run: no data lost, run failed with the reason, report rewritten later"
         COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/e2e/data_dir_unwritable_midrun.sh $<TARGET_FILE:standcal>)
set_tests_properties("e2e: data directory unwritable mid-run: no data lost, run failed with the reason, report rewritten later"
                     PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180 RUN_SERIAL TRUE)

# The fault-injection campaign (not a test: scripts/fault-campaign.sh runs it,
# docs/reliability.md holds its table). Its fast subset is e2e_faults_test.cpp.
add_executable(fault_campaign ${CMAKE_CURRENT_LIST_DIR}/e2e/fault_campaign.cpp)
target_link_libraries(fault_campaign PRIVATE standcal::run yaml-cpp)
target_compile_definitions(fault_campaign PRIVATE
  STANDCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  STANDCAL_BINARY="$<TARGET_FILE:standcal>"
  STANDCAL_TEST_PLAN_CACHE="${STANDCAL_TEST_PLAN_CACHE}")
add_dependencies(fault_campaign standcal standsim)

# The per-bench template unit, verified as an instance (standcal@bench1).
add_test(NAME "e2e: systemd template unit standcal@.service passes systemd-analyze verify as an instance"
         COMMAND ${CMAKE_CURRENT_LIST_DIR}/e2e/verify_unit.sh ${CMAKE_SOURCE_DIR}/systemd/standcal@.service $<TARGET_FILE:standcal> bench1)
set_tests_properties("e2e: systemd template unit standcal@.service passes systemd-analyze verify as an instance"
                     PROPERTIES SKIP_RETURN_CODE 77)
