# limo_harness: scenarios (YAML binding), and later the run loop, result writers and sweeps.
add_library(limo_harness
  config.cpp
)
# Headers are included as "harness/config.hpp".
target_include_directories(limo_harness PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(limo_harness PUBLIC limo_core yaml-cpp Eigen3::Eigen)
limo_set_target_properties(limo_harness)
