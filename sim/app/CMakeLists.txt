# limo: the command line. main.cpp registers the verbs; each verb lives in cmd_<verb>.cpp.
add_executable(limo main.cpp cmd_eval.cpp cmd_run.cpp cmd_export.cpp cmd_summary.cpp cmd_sweep.cpp sweep_slurm.cpp)
target_link_libraries(limo PRIVATE limo_metrics limo_harness limo_sweep CLI11::CLI11 nlohmann_json::nlohmann_json)
limo_set_target_properties(limo)

# limo_slurm: a list of commands as one Slurm job array (jobs.tsv, sweep.sbatch, markers).
add_library(limo_slurm STATIC slurm_array.cpp)
target_include_directories(limo_slurm PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
limo_set_target_properties(limo_slurm)
target_link_libraries(limo PRIVATE limo_slurm)
