# What a continued run is checked for against the run straight through: the same bytes in
# each of the given output files, and a series longer than the interrupted run's (so the
# continuation did run). Included by the programs' restart scripts.
function(same_bytes straight continued)
  foreach(f ${ARGN})
    execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files "${straight}/${f}" "${continued}/${f}"
                    RESULT_VARIABLE differ)
    if(differ)
      message(FATAL_ERROR "${f}: the continued run differs from the run straight through")
    endif()
    message(STATUS "${f}: the same bytes")
  endforeach()
endfunction()

function(longer_series interrupted continued)
  file(STRINGS "${interrupted}" before)
  file(STRINGS "${continued}" after)
  list(LENGTH before nbefore)
  list(LENGTH after nafter)
  if(NOT nafter GREATER nbefore)
    message(FATAL_ERROR
            "${continued}: ${nafter} lines, not longer than the interrupted run's ${nbefore} (${interrupted})")
  endif()
endfunction()
