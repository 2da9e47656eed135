# limo_world: the MuJoCo world (car, tire model, cone tracks, driver).
add_library(limo_world
  src/actors.cpp
  src/car_params.cpp
  src/driver.cpp
  src/mujoco_util.cpp
  src/road.cpp
  src/runs.cpp
  src/scene.cpp
  src/tire_model.cpp
  src/track.cpp
  src/track_io.cpp
  src/track_layouts.cpp
  src/world.cpp)
target_include_directories(limo_world PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(limo_world PUBLIC limo_core mujoco::mujoco Eigen3::Eigen PRIVATE yaml-cpp limo_geometry)
limo_set_target_properties(limo_world)

# world_trace: CSV traces of the standard runs (for figures and tuning).
add_executable(world_trace tools/world_trace.cpp)
target_link_libraries(world_trace PRIVATE limo_world)
limo_set_target_properties(world_trace)
