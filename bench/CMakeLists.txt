# Google Benchmark programs, one folder per module; binaries land in build/bin.
foreach(dir core world sensors render harness)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    if(dir STREQUAL "core" OR LIMO_BUILD_SIM)
      add_subdirectory(${dir})
    endif()
  endif()
endforeach()
