# standcal::config — checked YAML access shared by every component's Options loader.
add_library(standcal_config src/section.cpp)
add_library(standcal::config ALIAS standcal_config)
target_include_directories(standcal_config PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/generated>)
target_link_libraries(standcal_config PUBLIC standcal::common yaml-cpp)
