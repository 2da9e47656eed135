# limo_metrics: trajectory and track-limit metrics. Eigen and the standard library only,
# so tests, the scenario runner, sweeps and reports can all use it.
add_library(limo_metrics
  src/trajectory.cpp
  src/trajectory_io.cpp
  src/association.cpp
  src/alignment.cpp
  src/pose_error.cpp
  src/incremental_error.cpp
  src/kitti_drift.cpp
  src/statistics.cpp
  src/polyline.cpp
  src/evaluation.cpp)
target_include_directories(limo_metrics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(limo_metrics PUBLIC Eigen3::Eigen)
limo_set_target_properties(limo_metrics)
