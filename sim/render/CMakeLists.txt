# Rendering, in three targets so that no target links two GL implementations:
#   limo_render_base  images/PNG, colour maps, cameras, overlays and their painter. No GL
#                     library: the painter fetches GL entry points through a loader.
#   limo_render       off-screen MuJoCo rendering through OSMesa (links libOSMesa only).
#   limo_viewer       live GLFW window (links glfw, which loads libGL itself).
# Never link OpenGL::GL next to limo_render: own GL calls would bind to glvnd and do nothing
# in an OSMesa context (FACTS.md). See README in this folder for using both in one process.

add_library(limo_render_base
  src/image.cpp
  src/colormap.cpp
  src/camera.cpp
  src/scene_camera.cpp
  src/overlay_painter.cpp)
target_include_directories(limo_render_base PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# OSMesa's include dir supplies <GL/gl.h> for enum values only; no GL library is linked.
target_include_directories(limo_render_base PRIVATE ${OSMESA_INCLUDE_DIRS})
target_link_libraries(limo_render_base PUBLIC Eigen3::Eigen mujoco::mujoco PRIVATE PNG::PNG)
limo_set_target_properties(limo_render_base)

add_library(limo_render src/offscreen_renderer.cpp src/run_renders.cpp)
target_link_libraries(limo_render PUBLIC limo_render_base PRIVATE PkgConfig::OSMESA)
limo_set_target_properties(limo_render)

add_library(limo_viewer src/viewer.cpp)
target_link_libraries(limo_viewer PUBLIC limo_render_base PRIVATE glfw)
limo_set_target_properties(limo_viewer)

# Example: a small inline scene in the live window (also the headless smoke test's program).
add_executable(limo_viewer_demo apps/viewer_demo.cpp)
target_link_libraries(limo_viewer_demo PRIVATE limo_viewer)
limo_set_target_properties(limo_viewer_demo)

# Example: the same scene rendered off-screen to PNGs (top, chase, free views with overlays).
add_executable(limo_render_demo apps/render_demo.cpp)
target_link_libraries(limo_render_demo PRIVATE limo_render)
limo_set_target_properties(limo_render_demo)
