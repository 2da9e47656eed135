# limo_harness: scenarios (YAML binding), the run loop, scoring, run folders, export.
add_library(limo_harness
  config.cpp
  scenario.cpp
  runner.cpp
  run_metrics.cpp
  run_folder.cpp
  exporter.cpp
  summary.cpp
)
# Headers are included as "harness/config.hpp".
target_include_directories(limo_harness PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(limo_harness PUBLIC limo_core yaml-cpp Eigen3::Eigen
  limo_world limo_sensors limo_metrics nlohmann_json::nlohmann_json)
limo_set_target_properties(limo_harness)

# limo_sweep: parameter sweeps over `limo run` (grid, local parallel runner, collection).
add_library(limo_sweep sweep.cpp sweep_runner.cpp)
target_link_libraries(limo_sweep PUBLIC limo_harness PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(limo_sweep PRIVATE LIMO_SOURCE_DIR="${LIMO_SOURCE_DIR}")
limo_set_target_properties(limo_sweep)
