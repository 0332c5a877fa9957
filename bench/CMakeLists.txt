# Benchmarks: not tests. Each prints its measurement next to a baseline
# measured in the same run.
add_executable(bench_plan plan_bench.cpp)
target_link_libraries(bench_plan PRIVATE standcal::estimator PkgConfig::CLP)
add_executable(bench_joint joint_bench.cpp)
target_link_libraries(bench_joint PRIVATE standcal::estimator standcal::config)
target_compile_definitions(bench_joint PRIVATE STANDCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
