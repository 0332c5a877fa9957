# standcal::common — what every layer may include without the drivers:
# errors as values (result.hpp), the wall/stand clock (clock.hpp,
# virtual_clock.hpp) and the one-process lock on a file (file_lock.hpp).
add_library(standcal_common STATIC src/file_lock.cpp)
add_library(standcal::common ALIAS standcal_common)
target_include_directories(standcal_common PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
