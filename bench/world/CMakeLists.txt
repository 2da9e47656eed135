add_executable(bench_physics bench_physics.cpp)
target_link_libraries(bench_physics PRIVATE limo_world benchmark::benchmark_main)
target_compile_definitions(bench_physics PRIVATE LIMO_SOURCE_DIR="${LIMO_SOURCE_DIR}")
limo_set_target_properties(bench_physics)
