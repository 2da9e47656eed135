# Runs one scenario for ctest: cmake -DLIMO=<limo> -DSCENARIO=<file.yaml> -DOUT=<dir> -P run_scenario.cmake
# Pass = `limo run` exits 0. A scenario with a `known_failure:` key is a strict expected
# failure: exit 1 (criteria not met) passes as XFAIL, exit 0 fails as XPASS (the criteria hold
# now: remove the key), anything else (bad input, crash) fails.
file(STRINGS ${SCENARIO} known REGEX "^known_failure:")
# An empty `known_failure: ""` clears the one a `base:` file gave: no known failure.
if(known MATCHES "^known_failure:[ ]*(\"\"|'')?[ ]*$")
  set(known "")
endif()
execute_process(COMMAND ${LIMO} run ${SCENARIO} --quiet --out ${OUT} RESULT_VARIABLE rc)
if(known)
  string(REGEX REPLACE "^known_failure:[ ]*" "" reason "${known}")
  if(rc EQUAL 1)
    message(STATUS "XFAIL ${SCENARIO}: criteria not met, as known: ${reason}")
  elseif(rc EQUAL 0)
    message(FATAL_ERROR "XPASS ${SCENARIO}: the criteria hold now; remove its known_failure key")
  else()
    message(FATAL_ERROR "${SCENARIO}: limo run exited ${rc} (expected 1, a known failure)")
  endif()
elseif(NOT rc EQUAL 0)
  message(FATAL_ERROR "${SCENARIO}: limo run exited ${rc}")
endif()
