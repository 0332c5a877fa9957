# standcal::calibration — the calibration as a product: the block's model
# (calibration.yaml: writer, validating loader) and its compensation applied to
# raw readings. Deliberately small: it depends on config (checked YAML access),
# common (errors as values, the atomic file write),
# Eigen and yaml-cpp only, so a block's navigation software can link it without
# the daemon, the drivers or the solvers (docs/calibration.md).
file(GLOB STANDCAL_CALIBRATION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(standcal_calibration ${STANDCAL_CALIBRATION_SOURCES})
add_library(standcal::calibration ALIAS standcal_calibration)
target_include_directories(standcal_calibration PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> PRIVATE src)
target_link_libraries(standcal_calibration PUBLIC Eigen3::Eigen standcal::config standcal::common yaml-cpp)
