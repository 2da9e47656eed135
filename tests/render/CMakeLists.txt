limo_add_gtest(render_test SOURCES render_test.cpp LIBS limo_render)
