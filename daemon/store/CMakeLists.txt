# standcal::store — what a run keeps on disk: the run store (one SQLite file
# per run), the daemon's run queue, the block registry, and the one atomic
# text-file write (docs/architecture.md). The SQLite wrapper is private.
add_library(standcal_store
  src/block_registry.cpp
  src/run_queue.cpp
  src/run_store.cpp
  src/sha256.cpp
)
add_library(standcal::store ALIAS standcal_store)
target_include_directories(standcal_store PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> PRIVATE src)
target_link_libraries(standcal_store PUBLIC standcal::checks standcal::settings standcal::calibration standcal::common
  PRIVATE PkgConfig::SQLITE3 fmt::fmt)
