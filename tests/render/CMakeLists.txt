limo_add_gtest(render_test SOURCES render_test.cpp LIBS limo_render)

# The live window, through the demo program under xvfb-run (skips if xvfb-run is absent).
limo_add_gtest(render_viewer_smoke_test SOURCES viewer_smoke_test.cpp LIBS limo_render_base)
add_dependencies(render_viewer_smoke_test limo_viewer_demo)
target_compile_definitions(render_viewer_smoke_test PRIVATE
  LIMO_VIEWER_DEMO="$<TARGET_FILE:limo_viewer_demo>")

# The Viewer in-process, next to an OffscreenRenderer (one process, both GL stacks).
# It needs a display, so ctest starts the whole binary under xvfb-run.
add_executable(render_viewer_test viewer_test.cpp)
target_link_libraries(render_viewer_test PRIVATE limo_viewer limo_render glfw GTest::gtest
  GTest::gtest_main)
limo_set_target_properties(render_viewer_test)
find_program(LIMO_XVFB_RUN xvfb-run)
if(LIMO_XVFB_RUN)
  add_test(NAME render_viewer_test
    COMMAND ${LIMO_XVFB_RUN} -a -s "-screen 0 1280x1024x24" $<TARGET_FILE:render_viewer_test>)
else()
  add_test(NAME render_viewer_test COMMAND render_viewer_test)  # skips: no DISPLAY
endif()
set_tests_properties(render_viewer_test PROPERTIES LABELS unit TIMEOUT 300
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
