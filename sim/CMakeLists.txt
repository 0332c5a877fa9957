# standcal::sim — the simulated stand and accelerometer block (docs/simulator.md),
# and the program standsim serving them over the real wire protocols.
add_library(standcal_sim
  src/block.cpp
  src/command_replies.cpp
  src/command_server.cpp
  src/endpoints.cpp
  src/exact_model.cpp
  src/in_process_devices.cpp
  src/in_process_rig.cpp
  src/pty.cpp
  src/rig.cpp
  src/simulator.cpp
  src/standsim_process.cpp
  src/stand.cpp
)
add_library(standcal::sim ALIAS standcal_sim)
# The simulator's configuration schema (hardware.simulator, standsim --config)
# on its own: the run's settings check it at start-up without linking the
# simulator itself (docs/architecture.md).
add_library(standcal_sim_options src/options.cpp)
add_library(standcal::sim_options ALIAS standcal_sim_options)
target_include_directories(standcal_sim_options PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(standcal_sim_options PUBLIC standcal::config standcal::drivers standcal::estimator Eigen3::Eigen)
target_include_directories(standcal_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> PRIVATE src)
target_link_libraries(standcal_sim
  PUBLIC standcal::sim_options standcal::common standcal::config standcal::estimator standcal::drivers Eigen3::Eigen
  PRIVATE PkgConfig::MODBUS spdlog::spdlog fmt::fmt Threads::Threads util)

add_executable(standsim src/standsim_main.cpp)
target_link_libraries(standsim PRIVATE standcal::sim standcal::config spdlog::spdlog Threads::Threads)
install(TARGETS standsim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
