# Core benchmarks (Google Benchmark). bench_odometry reuses the synthetic world of the core tests.
add_executable(bench_odometry bench_odometry.cpp)
target_include_directories(bench_odometry PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)
target_link_libraries(bench_odometry PRIVATE limo_core benchmark::benchmark)
limo_set_target_properties(bench_odometry)
