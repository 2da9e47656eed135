# limo_slurm's files and array script, checked with bash alone (label `unit`).
limo_add_gtest(test_slurm_array SOURCES test_slurm_array.cpp LIBS limo_slurm)

# The real thing (label `cluster`): a single-node Slurm started by slurm_local.sh in a temp
# folder, a 4-run sweep submitted with `limo sweep --slurm`, collected, compared with the same
# sweep run locally; plus bad input. Needs root and slurm-wlm/munge, otherwise SKIP (77).
if(TARGET limo)
  add_test(NAME cluster.slurm_bad_input
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_bad_input.sh $<TARGET_FILE:limo> ${LIMO_SOURCE_DIR})
  set_tests_properties(cluster.slurm_bad_input PROPERTIES LABELS unit TIMEOUT 120)
  add_test(NAME cluster.sweep_on_slurm
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sweep_on_slurm.sh $<TARGET_FILE:limo> ${LIMO_SOURCE_DIR})
  set_tests_properties(cluster.sweep_on_slurm PROPERTIES
    LABELS cluster TIMEOUT 900 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
endif()
