# standcal::config — checked YAML access shared by every component's Options loader,
# and whole-file atomic writes with the error in words (atomic_file.hpp, over
# standcal::common's).
add_library(standcal_config src/section.cpp src/atomic_file.cpp)
add_library(standcal::config ALIAS standcal_config)
target_include_directories(standcal_config PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/generated>)
target_link_libraries(standcal_config PUBLIC standcal::common yaml-cpp)
