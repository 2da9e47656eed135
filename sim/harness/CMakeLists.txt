# limo_harness: scenarios (YAML binding), the run loop, scoring, run folders, export.
add_library(limo_harness
  config.cpp
  realism.cpp
  scenario.cpp
  runner.cpp
  run_metrics.cpp
  map_product.cpp
  run_folder.cpp
  exporter.cpp
  log_replay.cpp
  summary.cpp
)
# Headers are included as "harness/config.hpp".
target_include_directories(limo_harness PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(limo_harness PUBLIC limo_core yaml-cpp Eigen3::Eigen
  limo_world limo_sensors limo_metrics limo_common nlohmann_json::nlohmann_json)
limo_set_target_properties(limo_harness)

# limo_slurm: a list of commands as one Slurm job array (jobs.tsv, sweep.sbatch, markers).
add_library(limo_slurm slurm_array.cpp)
target_include_directories(limo_slurm PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(limo_slurm PUBLIC limo_common)
limo_set_target_properties(limo_slurm)

# limo_sweep: parameter sweeps over `limo run` (grid, local parallel runner, collection), run
# here or as a Slurm job array (sweep_slurm.cpp); comparisons of methods over scenarios or a
# sweep (compare.cpp).
add_library(limo_sweep sweep.cpp sweep_collect.cpp sweep_runner.cpp sweep_slurm.cpp compare.cpp
  compare_collect.cpp
  compare_slurm.cpp)
target_link_libraries(limo_sweep PUBLIC limo_harness limo_slurm
  PRIVATE nlohmann_json::nlohmann_json)
limo_set_target_properties(limo_sweep)
