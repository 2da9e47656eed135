limo_add_gtest(harness_config_test SOURCES config_test.cpp LIBS limo_harness)
