# standcal::planning — the pure decisions about what a run will do and what it
# will cost: the accuracy-driven choice of dwell and plan (and its record), the
# bench-time prediction and record, where the verification positions go
# (docs/architecture.md). The run and the report both use it.
add_library(standcal_planning
  src/accuracy_choice.cpp
  src/accuracy_dwell.cpp
  src/accuracy_record.cpp
  src/bench_time.cpp
  src/verification_positions.cpp
)
add_library(standcal::planning ALIAS standcal_planning)
target_include_directories(standcal_planning PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(standcal_planning PUBLIC standcal::settings standcal::store standcal::estimator standcal::common
  yaml-cpp PRIVATE standcal::config fmt::fmt)
