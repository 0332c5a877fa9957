# standcal::run — a calibration run: the loop and its steps (plan, move,
# settle, acquire, check, store, estimate, verify, report), operator commands,
# resuming, the console output (docs/architecture.md, docs/daemon.md §6). The
# devices are injected (devices.hpp): the run depends on neither the hardware
# factory nor the simulator.
add_library(standcal_run
  src/acquire.cpp
  src/block_settle.cpp
  src/console.cpp
  src/devices.cpp
  src/move.cpp
  src/position_measurer.cpp
  src/position_sequencer.cpp
  src/progress_line.cpp
  src/report_now.cpp
  src/run_accuracy.cpp
  src/run_calibration.cpp
  src/run_conclusion.cpp
  src/run_control.cpp
  src/run_estimation.cpp
  src/run_loop.cpp
  src/run_plan.cpp
  src/run_plan_source.cpp
  src/run_report.cpp
  src/run_session.cpp
  src/run_stop.cpp
  src/settle.cpp
  src/store_attempt.cpp
  src/stored_run.cpp
  src/verification.cpp
)
add_library(standcal::run ALIAS standcal_run)
target_include_directories(standcal_run PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> PRIVATE src)
target_link_libraries(standcal_run PUBLIC standcal::report standcal::planning standcal::control standcal::store
  standcal::checks standcal::settings standcal::calibration standcal::estimator standcal::drivers standcal::common
  PRIVATE standcal::config spdlog::spdlog fmt::fmt yaml-cpp)
