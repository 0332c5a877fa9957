# Benchmarks: not tests. Each prints its measurement next to a baseline
# measured in the same run.
add_executable(bench_plan plan_bench.cpp)
target_link_libraries(bench_plan PRIVATE standcal::estimator PkgConfig::CLP)
add_executable(bench_joint joint_bench.cpp)
target_link_libraries(bench_joint PRIVATE standcal::estimator standcal::config)
target_compile_definitions(bench_joint PRIVATE STANDCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# Monte Carlo validation of the guarantee: the real binary against the simulator.
add_executable(bench_guarantee guarantee_bench.cpp)
target_include_directories(bench_guarantee PRIVATE ${CMAKE_SOURCE_DIR}/tests)
target_link_libraries(bench_guarantee PRIVATE yaml-cpp Eigen3::Eigen)
target_compile_definitions(bench_guarantee PRIVATE STANDCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                           STANDCAL_BINARY="$<TARGET_FILE:standcal>")
add_dependencies(bench_guarantee standcal standsim)
# Bench time at equal guaranteed errors: the paper's plans, the per-target
# union, joint plans; the joint plan's computation with and without the cache.
add_executable(bench_plan_time plan_time_bench.cpp)
target_link_libraries(bench_plan_time PRIVATE standcal::planning standcal::estimator standcal::config yaml-cpp)
target_compile_definitions(bench_plan_time PRIVATE STANDCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# A reader per device against a slow turntable: blocks at 1-4 kHz over a pty
# (standsim in real time), the daemon's own acquisition and dwell checks.
add_executable(bench_block_stream block_stream_bench.cpp)
target_include_directories(bench_block_stream PRIVATE ${CMAKE_SOURCE_DIR}/daemon/run/src)
target_link_libraries(bench_block_stream PRIVATE standcal::run standcal::drivers standcal::sim spdlog::spdlog)
target_compile_definitions(bench_block_stream PRIVATE STANDSIM_BINARY="$<TARGET_FILE:standsim>")
add_dependencies(bench_block_stream standsim)
# The guarantee with several blocks on one fixture, at the estimator's level:
# the independent reference model's readings, each block estimated, the
# stand's errors combined.
add_executable(bench_guarantee_blocks blocks_guarantee_bench.cpp)
target_include_directories(bench_guarantee_blocks PRIVATE ${CMAKE_SOURCE_DIR}/tests)
target_link_libraries(bench_guarantee_blocks PRIVATE standcal::estimator standcal::config fmt::fmt)
target_compile_definitions(bench_guarantee_blocks PRIVATE STANDCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# Several blocks in one run: the shared plan against the single-block runs.
add_executable(bench_multi_block multi_block_bench.cpp)
target_link_libraries(bench_multi_block PRIVATE standcal::estimator standcal::config)
target_compile_definitions(bench_multi_block PRIVATE STANDCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
