add_executable(bench_lidar bench_lidar.cpp)
target_link_libraries(bench_lidar PRIVATE limo_sensors mujoco::mujoco embree benchmark::benchmark)
limo_set_target_properties(bench_lidar)
