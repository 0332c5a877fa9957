# test_runloop: the run loop's policies as whole runs in this process against
# the fake backend (the simulator's stand and block on a virtual clock): each
# case takes well under a second. The wire is tested by test_e2e. Its sources:
# tests/run/ but the progress line's unit test (test_daemon).
file(GLOB STANDCAL_RUNLOOP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_LIST_DIR}/run/*_test.cpp)
list(REMOVE_ITEM STANDCAL_RUNLOOP_TEST_SOURCES ${CMAKE_CURRENT_LIST_DIR}/run/progress_line_test.cpp)
add_executable(test_runloop ${STANDCAL_RUNLOOP_TEST_SOURCES})
target_link_libraries(test_runloop PRIVATE standcal_catch_main standcal::hardware standcal::run standcal::sim yaml-cpp)
target_compile_definitions(test_runloop PRIVATE STANDCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
standcal_discover_tests(test_runloop TEST_PREFIX "runloop: " PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)
