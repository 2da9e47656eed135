add_executable(bench_harness bench_harness.cpp)
target_link_libraries(bench_harness PRIVATE limo_harness benchmark::benchmark)
target_compile_definitions(bench_harness PRIVATE LIMO_SOURCE_DIR="${LIMO_SOURCE_DIR}")
limo_set_target_properties(bench_harness)
