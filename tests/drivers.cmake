# test_drivers: unit tests of the drivers library, and integration tests against
# the simulator (standsim), started by sim::StandsimProcess.
file(GLOB STANDCAL_DRIVERS_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_LIST_DIR}/drivers/*_test.cpp)
add_executable(test_drivers ${STANDCAL_DRIVERS_TEST_SOURCES})
target_link_libraries(test_drivers PRIVATE standcal_catch_main standcal::drivers standcal::sim standcal::config
  PkgConfig::MODBUS Threads::Threads util)
# The shipped device descriptions (config/devices/), read by the tests.
target_compile_definitions(test_drivers PRIVATE STANDCAL_DEVICES_DIR="${CMAKE_SOURCE_DIR}/config/devices"
  STANDCAL_DOCS_DIR="${CMAKE_SOURCE_DIR}/docs"
  STANDSIM_PATH="$<TARGET_FILE:standsim>")
add_dependencies(test_drivers standsim)
standcal_discover_tests(test_drivers TEST_PREFIX "drivers: " PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)
