# limo_sensors: Embree spinning LiDAR, IMU model, fault injection, export writers.
add_library(limo_sensors
  src/lidar_model.cpp
  src/embree_scene.cpp
  src/spinning_lidar.cpp
  src/moving_bodies.cpp
  src/pose_motion.cpp
  src/imu_model.cpp
  src/fault_injector.cpp
  src/kitti_export.cpp)
target_include_directories(limo_sensors PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(limo_sensors PUBLIC limo_core Eigen3::Eigen mujoco::mujoco
  PRIVATE embree TBB::tbb limo_geometry)
limo_set_target_properties(limo_sensors)
