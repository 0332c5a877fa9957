# test_apps: the `standcal` command line over the real binary (tests/apps/):
# every command's help, usage errors, and the README's command list.
file(GLOB APPS_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_LIST_DIR}/apps/*_test.cpp)
add_executable(test_apps ${APPS_TEST_SOURCES})
target_link_libraries(test_apps PRIVATE standcal_catch_main)
target_compile_definitions(test_apps PRIVATE STANDCAL_BINARY="$<TARGET_FILE:standcal>"
  STANDCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(test_apps standcal)
standcal_discover_tests(test_apps TEST_PREFIX "apps: " PROPERTIES TIMEOUT 60)
