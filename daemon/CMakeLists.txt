# The service, as parts with one-way dependencies (docs/architecture.md).
add_subdirectory(settings)
add_subdirectory(checks)
add_subdirectory(store)
add_subdirectory(control)
add_subdirectory(planning)
add_subdirectory(report)
add_subdirectory(run)

# standcal::daemon — the run logic, store, control socket, reports, CLI commands.
# Sources are globbed so parts can be added without editing this file.
file(GLOB STANDCAL_DAEMON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(REMOVE_ITEM STANDCAL_DAEMON_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/main.cpp)
add_library(standcal_daemon ${STANDCAL_DAEMON_SOURCES})
add_library(standcal::daemon ALIAS standcal_daemon)
target_include_directories(standcal_daemon PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> PRIVATE src)
target_link_libraries(standcal_daemon PUBLIC standcal::settings standcal::checks standcal::store standcal::control standcal::planning standcal::report standcal::run standcal::calibration standcal::estimator standcal::drivers standcal::sim standcal::config
  spdlog::spdlog PkgConfig::SQLITE3 PkgConfig::SYSTEMD Threads::Threads)

add_executable(standcal src/main.cpp)
target_link_libraries(standcal PRIVATE standcal::daemon)
install(TARGETS standcal RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
