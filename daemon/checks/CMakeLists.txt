# standcal::checks — pure checks on recorded data: one dwell's angles and
# accelerometers, the stream's health, plausibility, the noise's Allan
# deviation (docs/architecture.md).
add_library(standcal_checks
  src/allan_deviation.cpp
  src/dwell_checks.cpp
  src/noise_characterisation.cpp
  src/plausibility_check.cpp
  src/position_checks.cpp
)
add_library(standcal::checks ALIAS standcal_checks)
target_include_directories(standcal_checks PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(standcal_checks PUBLIC standcal::settings standcal::drivers standcal::estimator standcal::common
  PRIVATE fmt::fmt)
