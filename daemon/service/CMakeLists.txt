# standcal::service — the queue daemon behind `standcal daemon`: the run
# queue worked through unattended, its requests on the control socket
# (submit, queue, cancel), systemd notification between runs.
add_library(standcal_service
  src/queue_daemon.cpp
  src/queue_requests.cpp
)
add_library(standcal::service ALIAS standcal_service)
target_include_directories(standcal_service PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> PRIVATE src)
target_link_libraries(standcal_service PUBLIC standcal::run standcal::control standcal::store standcal::settings
  PRIVATE standcal::hardware spdlog::spdlog)
