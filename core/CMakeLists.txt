# limo_core: the LIMO-Velo odometry. Depends on Eigen and the standard library only.
file(GLOB LIMO_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(limo_core ${LIMO_CORE_SOURCES})
target_include_directories(limo_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(limo_core PUBLIC Eigen3::Eigen Threads::Threads)
limo_set_target_properties(limo_core)
