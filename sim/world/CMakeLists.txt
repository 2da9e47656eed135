# limo_world: the MuJoCo world (car, tire model, cone tracks, driver).
add_library(limo_world
  src/car_params.cpp
  src/driver.cpp
  src/mujoco_util.cpp
  src/scene.cpp
  src/tire_model.cpp
  src/track.cpp
  src/track_io.cpp
  src/track_layouts.cpp
  src/world.cpp)
target_include_directories(limo_world PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(limo_world PUBLIC limo_core mujoco::mujoco Eigen3::Eigen PRIVATE yaml-cpp)
limo_set_target_properties(limo_world)
