# standcal — the command line: one file per command (cli.hpp lists them),
# command_line.cpp defines every command's options (CLI11), main.cpp
# dispatches. Everything the commands do is in the parts below
# (docs/architecture.md).
add_executable(standcal
  main.cpp
  command_line.cpp
  queue_client.cpp
  run_setup.cpp
  cli_apply.cpp
  cli_calibration.cpp
  cli_cancel.cpp
  cli_control.cpp
  cli_daemon.cpp
  cli_history.cpp
  cli_plan.cpp
  cli_plan_blocks.cpp
  cli_queue.cpp
  cli_report.cpp
  cli_run.cpp
  cli_submit.cpp
)
target_link_libraries(standcal PRIVATE standcal::service standcal::hardware standcal::run standcal::report
  standcal::planning standcal::control standcal::store standcal::settings standcal::calibration standcal::estimator
  standcal::config standcal::common spdlog::spdlog CLI11::CLI11 fmt::fmt)
install(TARGETS standcal RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
