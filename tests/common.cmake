# test_common: unit tests of standcal::common (the file lock, atomic file writes).
add_executable(test_common ${CMAKE_CURRENT_LIST_DIR}/common/atomic_file_test.cpp
                           ${CMAKE_CURRENT_LIST_DIR}/common/file_lock_test.cpp)
target_link_libraries(test_common PRIVATE standcal_catch_main standcal::common)
standcal_discover_tests(test_common TEST_PREFIX "common: " PROPERTIES TIMEOUT 60)
