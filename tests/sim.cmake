# test_sim: the simulator (sim/) — exact model vs the estimator's linear model,
# truth, stand dynamics, block stream, Modbus TCP/RTU served to real clients
# (libmodbus in-process; Debian's mbpoll against a standsim process: without
# mbpoll that case is reported as skipped).
file(GLOB STANDCAL_SIM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_LIST_DIR}/sim/*_test.cpp)
find_program(MBPOLL_EXECUTABLE mbpoll)
if(NOT MBPOLL_EXECUTABLE)
  message(STATUS "mbpoll not found: the mbpoll case of test_sim will be reported as skipped")
  set(MBPOLL_EXECUTABLE "")
endif()
add_executable(test_sim ${STANDCAL_SIM_TEST_SOURCES})
target_include_directories(test_sim PRIVATE ${CMAKE_SOURCE_DIR}/sim/testing)
target_link_libraries(test_sim PRIVATE standcal_catch_main standcal::sim standcal::estimator
  standcal::drivers standcal::config PkgConfig::MODBUS yaml-cpp Threads::Threads)
target_compile_definitions(test_sim PRIVATE STANDSIM_PATH="$<TARGET_FILE:standsim>"
  STANDCAL_DEVICES_DIR="${CMAKE_SOURCE_DIR}/config/devices" MBPOLL_PATH="${MBPOLL_EXECUTABLE}")
add_dependencies(test_sim standsim)
standcal_discover_tests(test_sim TEST_PREFIX "sim: " PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)
