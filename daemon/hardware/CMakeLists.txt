# standcal::hardware — the hardware factory: turns hardware.backend (real,
# simulated, fake) into the devices a run is given (standcal/run/devices.hpp).
# The only part that links the simulator (docs/architecture.md).
add_library(standcal_hardware
  src/hardware.cpp
  src/hardware_fake.cpp
  src/hardware_simulated.cpp
)
add_library(standcal::hardware ALIAS standcal_hardware)
target_include_directories(standcal_hardware PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> PRIVATE src)
target_link_libraries(standcal_hardware PUBLIC standcal::run standcal::settings standcal::drivers standcal::common
  PRIVATE standcal::sim standcal::store yaml-cpp)
