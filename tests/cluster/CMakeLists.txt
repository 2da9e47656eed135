# limo_slurm's files and array script, checked with bash alone (label `unit`).
limo_add_gtest(test_slurm_array SOURCES test_slurm_array.cpp LIBS limo_slurm)
