# Core benchmarks: the incremental kd-tree against a static nanoflann kd-tree.
add_executable(bench_ikd_tree bench_ikd_tree.cpp)
target_link_libraries(bench_ikd_tree PRIVATE limo_core nanoflann::nanoflann benchmark::benchmark)
limo_set_target_properties(bench_ikd_tree)
