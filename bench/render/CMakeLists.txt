add_executable(bench_render bench_render.cpp)
target_link_libraries(bench_render PRIVATE limo_render benchmark::benchmark_main)
target_include_directories(bench_render PRIVATE ${PROJECT_SOURCE_DIR}/sim/render/apps)
limo_set_target_properties(bench_render)
