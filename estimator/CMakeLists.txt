# standcal::estimator — pure computation: model, admissible sets, optimal
# guaranteed estimators (Clp; Ipopt cross-check), estimates, coarse calibration.
file(GLOB STANDCAL_ESTIMATOR_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# Several blocks in one run (the shared plan, the stand's combined errors): its
# own folder (src/ is at its size limit, check_parts.cmake).
list(APPEND STANDCAL_ESTIMATOR_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/multi_block/multi_block_plan.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/multi_block/shared_stand.cpp)
add_library(standcal_estimator ${STANDCAL_ESTIMATOR_SOURCES})
add_library(standcal::estimator ALIAS standcal_estimator)
target_include_directories(standcal_estimator PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> PRIVATE src)
target_link_libraries(standcal_estimator PUBLIC Eigen3::Eigen standcal::config standcal::common
  PRIVATE PkgConfig::CLP PkgConfig::IPOPT PkgConfig::CBC fmt::fmt)
