# test_calibration: the calibration library on its own (it links neither the
# daemon nor the drivers: that is part of what is tested), plus `standcal
# apply` over the real binary.
file(GLOB CALIBRATION_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_LIST_DIR}/calibration/*_test.cpp)
add_executable(test_calibration ${CALIBRATION_TEST_SOURCES})
target_link_libraries(test_calibration PRIVATE standcal_catch_main standcal::calibration standcal::estimator)
target_compile_definitions(test_calibration PRIVATE STANDCAL_BINARY="$<TARGET_FILE:standcal>")
add_dependencies(test_calibration standcal)
standcal_discover_tests(test_calibration TEST_PREFIX "calibration: " PROPERTIES TIMEOUT 120)
