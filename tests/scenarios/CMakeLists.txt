# The scenario suite (label `scenario`): one ctest per scenarios/*.yaml running `limo run`
# (pass = exit 0; a scenario with `known_failure:` must fail with exit 1, see
# run_scenario.cmake), then `scenario_summary`, which prints the table of all of them and writes
# results/summary.md and results/summary.html (with each run's report page) in the build tree.
# DEPENDS (not fixtures) orders the summary after every
# scenario under `ctest -j` and still runs it when some of them failed.
file(GLOB LIMO_SCENARIOS CONFIGURE_DEPENDS ${LIMO_SOURCE_DIR}/scenarios/*.yaml)
set(LIMO_SUITE_RESULTS ${CMAKE_BINARY_DIR}/results)
set(LIMO_SCENARIO_TESTS "")
foreach(file ${LIMO_SCENARIOS})
  get_filename_component(stem ${file} NAME_WE)
  # `in_suite: false` (a top-level line): a benchmark-only run (e.g. the full endurance).
  file(STRINGS ${file} not_in_suite REGEX "^in_suite: *false")
  if(not_in_suite)
    continue()
  endif()
  add_test(NAME scenario_${stem}
    COMMAND ${CMAKE_COMMAND} -DLIMO=$<TARGET_FILE:limo> -DSCENARIO=${file}
            -DOUT=${LIMO_SUITE_RESULTS}/${stem} -P ${CMAKE_CURRENT_SOURCE_DIR}/run_scenario.cmake
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  set_tests_properties(scenario_${stem} PROPERTIES LABELS scenario TIMEOUT 600)
  list(APPEND LIMO_SCENARIO_TESTS scenario_${stem})
endforeach()
add_test(NAME scenario_summary COMMAND limo summary ${LIMO_SUITE_RESULTS} --html
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
set_tests_properties(scenario_summary PROPERTIES LABELS scenario DEPENDS "${LIMO_SCENARIO_TESTS}"
  TIMEOUT 600)
