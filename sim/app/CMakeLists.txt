# limo: the command line. main.cpp registers the verbs; each verb lives in cmd_<verb>.cpp.
add_executable(limo main.cpp cmd_eval.cpp cmd_run.cpp cmd_export.cpp cmd_summary.cpp
  cmd_sweep.cpp sweep_slurm.cpp cmd_report.cpp cmd_view.cpp run_report.cpp)
# limo_render (OSMesa) and limo_viewer (GLFW) in one process: fine with Mesa, each context is
# made current only while it draws (sim/render/README.md).
target_link_libraries(limo PRIVATE limo_metrics limo_harness limo_sweep limo_render limo_viewer
  CLI11::CLI11 nlohmann_json::nlohmann_json)
# The report scripts of the source tree (env LIMO_SCRIPTS_DIR overrides, see run_report.cpp).
target_compile_definitions(limo PRIVATE
  LIMO_SOURCE_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts/report")
limo_set_target_properties(limo)

# limo_slurm: a list of commands as one Slurm job array (jobs.tsv, sweep.sbatch, markers).
add_library(limo_slurm STATIC slurm_array.cpp)
target_include_directories(limo_slurm PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
limo_set_target_properties(limo_slurm)
target_link_libraries(limo PRIVATE limo_slurm)
