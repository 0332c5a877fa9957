# standcal::common — what every layer may include without the drivers:
# errors as values (result.hpp) and the wall/stand clock (clock.hpp,
# virtual_clock.hpp). Header-only.
add_library(standcal_common INTERFACE)
add_library(standcal::common ALIAS standcal_common)
target_include_directories(standcal_common INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
