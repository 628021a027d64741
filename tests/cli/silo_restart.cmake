# A silo run interrupted and continued from its checkpoint gives the bytes of the run
# straight through: the discharge series, the free surfaces and the final snapshot (every
# field a restart keeps, the solvers' State and the measures), on 2 threads straight and 1
# thread continued, on an adaptive tree (maxlevel 6: the tree changes every few steps).
# EXTRA: more flags for every run, space-separated (the exit box's case: its solid plate is
# marked again by the continuation).
#   cmake -DPROGRAM=<build/examples/silo> -DWORK=<scratch dir> [-DEXTRA="flags"] -P silo_restart.cmake
include("${CMAKE_CURRENT_LIST_DIR}/check_continuation.cmake")
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
separate_arguments(extra UNIX_COMMAND "${EXTRA}")
set(common --maxlevel 6 --checkpoint-every 2 --fields 1 --quiet ${extra})
function(run threads)
  execute_process(COMMAND ${CMAKE_COMMAND} -E env OMP_NUM_THREADS=${threads} "${PROGRAM}" ${ARGN}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE stdout ERROR_VARIABLE stderr)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${PROGRAM} ${ARGN}: exit ${rc}: ${stderr}")
  endif()
  message(STATUS "${ARGN}: ${stdout}")
endfunction()
# the same output directory name each time: it is one of the parameters the snapshots hold
run(2 ${common} --end 6 --out "${WORK}/run")
file(RENAME "${WORK}/run" "${WORK}/straight")
run(2 ${common} --end 3.5 --out "${WORK}/run")
file(RENAME "${WORK}/run" "${WORK}/interrupted")
if(NOT EXISTS "${WORK}/interrupted/checkpoint.h5")
  message(FATAL_ERROR "the interrupted run wrote no checkpoint")
endif()
run(1 --restart "${WORK}/interrupted/checkpoint.h5" --end 6 --out "${WORK}/run")
file(READ "${WORK}/run/summary.json" summary)
if(NOT summary MATCHES "\"restarted_from\": \"[^\"]*checkpoint.h5\"")
  message(FATAL_ERROR "the continued run does not say it was restarted: ${summary}")
endif()
same_bytes("${WORK}/straight" "${WORK}/run" discharge.csv free_surfaces.csv final.h5)
# the continuation did run: the interrupted run's series is shorter
longer_series("${WORK}/interrupted/discharge.csv" "${WORK}/run/discharge.csv")
# a checkpoint that is not one, and one of another silo
execute_process(COMMAND "${PROGRAM}" --restart "${WORK}/straight/case.toml" --out "${WORK}/bad"
                RESULT_VARIABLE rc ERROR_VARIABLE stderr)
if(NOT rc EQUAL 1 OR NOT stderr MATCHES "--restart .*: cannot read the checkpoint" OR EXISTS "${WORK}/bad")
  message(FATAL_ERROR "--restart of a text file: exit ${rc}, '${stderr}'")
endif()
execute_process(COMMAND "${PROGRAM}" --restart "${WORK}/interrupted/checkpoint.h5" --maxlevel 7 --L 14.0625
                        --out "${WORK}/bad" RESULT_VARIABLE rc ERROR_VARIABLE stderr)
if(NOT rc EQUAL 1 OR NOT stderr MATCHES "the checkpoint is of another silo" OR EXISTS "${WORK}/bad")
  message(FATAL_ERROR "--restart with another maxlevel: exit ${rc}, '${stderr}'")
endif()
