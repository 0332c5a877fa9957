# standcal::common — what every layer may include without the drivers:
# errors as values (result.hpp), the wall/stand clock (clock.hpp,
# virtual_clock.hpp), the one-process lock on a file (file_lock.hpp) and the
# one way to replace a file whole (atomic_file.hpp).
add_library(standcal_common STATIC src/atomic_file.cpp src/file_lock.cpp)
add_library(standcal::common ALIAS standcal_common)
target_include_directories(standcal_common PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
