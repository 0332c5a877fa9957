# test_common: unit tests of standcal::common (the file lock).
add_executable(test_common common_file_lock.cpp)
target_link_libraries(test_common PRIVATE standcal_catch_main standcal::common)
standcal_discover_tests(test_common TEST_PREFIX "common: " PROPERTIES TIMEOUT 60)
