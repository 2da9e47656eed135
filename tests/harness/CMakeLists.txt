limo_add_gtest(harness_config_test SOURCES config_test.cpp config_set_test.cpp LIBS limo_harness)
limo_add_gtest(harness_scenario_test SOURCES scenario_test.cpp LIBS limo_harness)
target_compile_definitions(harness_scenario_test PRIVATE LIMO_BIN="$<TARGET_FILE:limo>")
add_dependencies(harness_scenario_test limo)
limo_add_gtest(harness_run_test SOURCES run_test.cpp LIBS limo_harness TIMEOUT 600)
limo_add_gtest(harness_sweep_test SOURCES sweep_test.cpp LIBS limo_sweep nlohmann_json::nlohmann_json)
# The documentation's YAML blocks and limo command lines load (docs_test.cpp).
limo_add_gtest(harness_docs_test SOURCES docs_test.cpp LIBS limo_sweep)
limo_add_gtest(harness_sweep_e2e_test SOURCES sweep_e2e_test.cpp LIBS nlohmann_json::nlohmann_json
  LABELS sweep TIMEOUT 900)
target_compile_definitions(harness_sweep_e2e_test PRIVATE LIMO_BIN="$<TARGET_FILE:limo>")
add_dependencies(harness_sweep_e2e_test limo)
# `limo odometry`'s replay against the live run, and the log reader's errors.
limo_add_gtest(harness_log_replay_test SOURCES log_replay_test.cpp LIBS limo_harness TIMEOUT 600)
# `limo compare` end to end: presets, an outside command, the tables against the runs' metrics.
limo_add_gtest(harness_compare_e2e_test SOURCES compare_e2e_test.cpp
  LIBS nlohmann_json::nlohmann_json LABELS compare TIMEOUT 900)
target_compile_definitions(harness_compare_e2e_test PRIVATE LIMO_BIN="$<TARGET_FILE:limo>")
add_dependencies(harness_compare_e2e_test limo)
limo_add_gtest(harness_map_product_test SOURCES map_product_test.cpp LIBS limo_harness)
