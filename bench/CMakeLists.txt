# Benchmarks: not tests. Each prints its measurement next to a baseline
# measured in the same run.
add_executable(bench_plan plan_bench.cpp)
target_link_libraries(bench_plan PRIVATE standcal::estimator PkgConfig::CLP)
