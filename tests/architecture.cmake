# The layering of docs/architecture.md checked on the sources: each part
# includes and links only the parts it may use; no folder holds more than 40
# source files or 6,000 source lines directly (architecture/check_parts.cmake).
add_test(NAME "architecture: every part uses only the parts below it, every folder within its size"
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -P ${CMAKE_CURRENT_LIST_DIR}/architecture/check_parts.cmake)
set_tests_properties("architecture: every part uses only the parts below it, every folder within its size"
                     PROPERTIES LABELS short TIMEOUT 60)
add_test(NAME "architecture: the layering check names an upward include, an upward link, sim outside hardware, a folder too large"
         COMMAND ${CMAKE_COMMAND} -DCHECK=${CMAKE_CURRENT_LIST_DIR}/architecture/check_parts.cmake
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/check_parts_selftest -P ${CMAKE_CURRENT_LIST_DIR}/architecture/check_parts_selftest.cmake)
set_tests_properties("architecture: the layering check names an upward include, an upward link, sim outside hardware, a folder too large"
                     PROPERTIES LABELS short TIMEOUT 60)
