limo_add_gtest(metrics_test
  SOURCES trajectory_io_test.cpp evo_reference_test.cpp alignment_test.cpp
          trajectory_error_test.cpp polyline_test.cpp
  LIBS limo_metrics)

# Runs the built `limo` program as a user would.
limo_add_gtest(limo_eval_test SOURCES limo_eval_test.cpp LIBS limo_metrics nlohmann_json::nlohmann_json)
target_compile_definitions(limo_eval_test PRIVATE LIMO_BIN="$<TARGET_FILE:limo>")
add_dependencies(limo_eval_test limo)
