# A discrete silo run interrupted and continued from its checkpoint gives the bytes of the
# run straight through: the discharge series, the solver's figures per step, the free
# surfaces, the grains at the end and the coarse-grained fields (one window averaged across
# the checkpoint), and a run to its default end from its last checkpoint. Bad continuations are refused with exit 1 and nothing written: a file
# that is not a checkpoint, a truncated one, and one continued with another parameter.
#   cmake -DPROGRAM=<build/examples/silo_discrete> -DWORK=<scratch dir> -P silo_discrete_restart.cmake
include("${CMAKE_CURRENT_LIST_DIR}/check_continuation.cmake")
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
# W = H = 12 d, 138 grains; the fields at t = 1 and 4 average over [0, 2] and [3, 5], so the
# checkpoint at t = 2 falls at the end of one window and the continuation fills the other
set(common --W 12 --H 12 --L 5 --fields 1,4 --checkpoint-every 2 --cache "${WORK}/piles")
function(run)
  execute_process(COMMAND "${PROGRAM}" ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE stdout ERROR_VARIABLE stderr)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${PROGRAM} ${ARGN}: exit ${rc}: ${stderr}")
  endif()
  message(STATUS "${ARGN}: ${stdout}")
endfunction()
run(${common} --end 6 --out "${WORK}/straight")
run(${common} --end 3.5 --out "${WORK}/interrupted")
if(NOT EXISTS "${WORK}/interrupted/checkpoint.bin")
  message(FATAL_ERROR "the interrupted run wrote no checkpoint")
endif()
run(--restart "${WORK}/interrupted/checkpoint.bin" --end 6 --threads 2 --out "${WORK}/continued")
file(READ "${WORK}/continued/summary.json" summary)
if(NOT summary MATCHES "\"restarted_from\": \"[^\"]*checkpoint.bin\"")
  message(FATAL_ERROR "the continued run does not say it was restarted")
endif()
same_bytes("${WORK}/straight" "${WORK}/continued" discharge.csv perfs.tsv free_surfaces.csv grains_end.csv
           fields_t1.csv fields_t4.csv pressure7_t4.csv profiles_t4.csv)
# the continuation did run: the interrupted series is shorter
longer_series("${WORK}/interrupted/perfs.tsv" "${WORK}/continued/perfs.tsv")
# a run to its default end (1.5 T0, about t = 45 here) continued from its last checkpoint
# (t = 40) without --end: the checkpoint's end, 0, reads back as the default
run(--W 12 --H 12 --L 5 --checkpoint-every 10 --cache "${WORK}/piles" --out "${WORK}/whole")
run(--restart "${WORK}/whole/checkpoint.bin" --out "${WORK}/tail")
same_bytes("${WORK}/whole" "${WORK}/tail" discharge.csv perfs.tsv free_surfaces.csv grains_end.csv fields_t10.csv)

function(refused pattern)
  execute_process(COMMAND "${PROGRAM}" ${ARGN} --out "${WORK}/bad" RESULT_VARIABLE rc ERROR_VARIABLE stderr)
  if(NOT rc EQUAL 1 OR NOT stderr MATCHES "${pattern}" OR EXISTS "${WORK}/bad")
    message(FATAL_ERROR "${ARGN}: exit ${rc}, '${stderr}'")
  endif()
  message(STATUS "refused: ${stderr}")
endfunction()
refused("--restart .*: not a checkpoint of silo_discrete" --restart "${WORK}/straight/summary.json")
# cut short after its parameters (the first 20000 of its bytes)
execute_process(COMMAND head -c 20000 "${WORK}/interrupted/checkpoint.bin" OUTPUT_FILE "${WORK}/cut.bin")
refused("--restart .*: cannot read the checkpoint \\(the state ends early\\)" --restart "${WORK}/cut.bin")
refused("W = 30.0 \\(the checkpoint's: W = 12.0\\): a continuation keeps the run's parameters"
        --restart "${WORK}/interrupted/checkpoint.bin" --W 30)
