# standcal::report — what a run's files say: report.yaml/html/svg, positions.csv,
# their sections and charts, the plan figure (admissible.svg), a block's
# history (table, JSON, figure) (docs/architecture.md). Writers from plain
# structs: no device, no socket, no run loop.
add_library(standcal_report
  src/block_history.cpp
  src/history_svg.cpp
  src/plan_figure.cpp
  src/report.cpp
  src/report_accuracy.cpp
  src/report_bench_time.cpp
  src/report_svg.cpp
  src/report_verification.cpp
  src/simulated_truth.cpp
)
add_library(standcal::report ALIAS standcal_report)
target_include_directories(standcal_report PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> PRIVATE src)
target_link_libraries(standcal_report PUBLIC standcal::planning standcal::store standcal::checks standcal::settings
  standcal::estimator PRIVATE standcal::config yaml-cpp nlohmann_json::nlohmann_json fmt::fmt)
