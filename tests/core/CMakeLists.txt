limo_add_gtest(core_so3_test SOURCES so3_test.cpp LIBS limo_core)
limo_add_gtest(core_ikd_tree_test SOURCES ikd_tree_test.cpp LIBS limo_core)
limo_add_gtest(core_localizer_test SOURCES localizer_test.cpp LIBS limo_core)
