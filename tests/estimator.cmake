file(GLOB ESTIMATOR_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_LIST_DIR}/estimator/*_test.cpp)
add_executable(test_estimator ${ESTIMATOR_TEST_SOURCES})
target_link_libraries(test_estimator PRIVATE standcal_catch_main standcal::estimator standcal::planning)
# The internal subset simplex of the joint plan's exchange is tested directly.
target_include_directories(test_estimator PRIVATE ${CMAKE_SOURCE_DIR}/estimator/src)
target_compile_definitions(test_estimator PRIVATE
  STANDCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  STANDCAL_BINARY="$<TARGET_FILE:standcal>")
add_dependencies(test_estimator standcal)
standcal_discover_tests(test_estimator TEST_PREFIX "estimator: ")
