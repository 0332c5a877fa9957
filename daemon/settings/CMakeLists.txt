# standcal::settings — the run configuration: options structs and their YAML
# parsing, checked once at start-up (docs/architecture.md). No device, store or
# socket code: only the drivers' and the simulator's options headers.
add_library(standcal_settings
  src/accuracy_options.cpp
  src/block_entries.cpp
  src/check_options.cpp
  src/config_file.cpp
  src/control_options.cpp
  src/daemon_config.cpp
  src/hardware_options.cpp
  src/store_options.cpp
  src/verify_options.cpp
)
add_library(standcal::settings ALIAS standcal_settings)
target_include_directories(standcal_settings PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(standcal_settings PUBLIC standcal::config standcal::drivers standcal::estimator
  standcal::sim_options PRIVATE fmt::fmt)
