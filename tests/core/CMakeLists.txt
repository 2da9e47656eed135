limo_add_gtest(core_so3_test SOURCES so3_test.cpp LIBS limo_core)
limo_add_gtest(core_localizer_test SOURCES localizer_test.cpp LIBS limo_core)
limo_add_gtest(core_odometry_test SOURCES odometry_test.cpp LIBS limo_core)
