limo_add_gtest(world_tire_test SOURCES tire_model_test.cpp LIBS limo_world)
limo_add_gtest(world_track_test SOURCES track_test.cpp LIBS limo_world)
limo_add_gtest(world_scene_test SOURCES scene_test.cpp LIBS limo_world)
limo_add_gtest(world_runs_test SOURCES runs_test.cpp LIBS limo_world TIMEOUT 600)
