# The Beverloo series resumes where it stopped (scripts/beverloo.py, here --discrete): three
# outlets of a small discrete silo (W = H = 12 d, 138 grains) run straight through. Run
# again, every run is reused and the fit is the same. With one run's summary removed (a
# series stopped after that run's last checkpoint) that run is continued from its
# checkpoint to the same measures and series, bit for bit, on two threads where it began on
# one, and the others are reused.
# Another --cap starts every run afresh. Whether a fit comes out (two steady runs of three
# so small) depends on the realisation, so the series' exit 2 for "no fit" is accepted and
# every run's Qbar is compared along with C and k (null without a fit).
#   cmake -DPYTHON=<python3> -DSCRIPT=<scripts/beverloo.py> -DSILO=<build/examples/silo>
#         -DWORK=<scratch dir> -P beverloo_resume.cmake
include("${CMAKE_CURRENT_LIST_DIR}/check_continuation.cmake")
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
set(out "${WORK}/series")
set(common --discrete --W 12 --H 12 --outlets 4.5,6,7.5 --jobs 2 --checkpoint-every 10 --no-plot --silo "${SILO}"
           --out "${out}")

# runs the series; its terminal lines in the variable named by `lines`
function(series lines)
  execute_process(COMMAND "${PYTHON}" "${SCRIPT}" ${common} ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE stdout
                  ERROR_VARIABLE stderr)
  if(NOT rc EQUAL 0 AND NOT (rc EQUAL 2 AND stderr MATCHES "^beverloo: fewer than two steady runs: no fit\n$"))
    message(FATAL_ERROR "beverloo.py ${ARGN}: exit ${rc}: ${stderr}${stdout}")
  endif()
  message(STATUS "beverloo.py ${ARGN}:\n${stdout}")
  set(${lines} "${stdout}" PARENT_SCOPE)
endfunction()

function(count pattern text expected)
  string(REGEX MATCHALL "${pattern}" found "${text}")
  list(LENGTH found n)
  if(NOT n EQUAL expected)
    message(FATAL_ERROR "'${pattern}': ${n} lines, ${expected} expected")
  endif()
endfunction()

# the same value of `key` (a JSON path) in two JSON files
function(same_value a b)
  file(READ "${a}" ja)
  file(READ "${b}" jb)
  string(JSON va GET "${ja}" ${ARGN})
  string(JSON vb GET "${jb}" ${ARGN})
  if(NOT va STREQUAL vb)
    message(FATAL_ERROR "${ARGN}: ${va} in ${a}, ${vb} in ${b}")
  endif()
endfunction()

series(first)
count("(reused|continued) from" "${first}" 0)
file(COPY "${out}/beverloo.json" "${out}/L_6/summary.json" "${out}/L_6/discharge.csv" "${out}/L_6/perfs.tsv"
     DESTINATION "${WORK}/first")
if(NOT EXISTS "${out}/L_6/checkpoint.bin")
  message(FATAL_ERROR "the L = 6 run wrote no checkpoint")
endif()

file(TIMESTAMP "${out}/L_4.5/summary.json" written "%s")
series(again)
count("reused from" "${again}" 3)
file(TIMESTAMP "${out}/L_4.5/summary.json" rewritten "%s")
if(NOT written STREQUAL rewritten)
  message(FATAL_ERROR "the reused L = 4.5 run was run again")
endif()
foreach(path C k "runs;0;qbar" "runs;1;qbar" "runs;2;qbar")
  same_value("${WORK}/first/beverloo.json" "${out}/beverloo.json" ${path})
endforeach()

# stopped after its last checkpoint: no summary yet; continued on another thread count,
# which is not a setting (the bits do not depend on it)
file(REMOVE "${out}/L_6/summary.json")
series(resumed --threads 2)
count("continued from [^\n]*L_6" "${resumed}" 1)
count("reused from" "${resumed}" 2)
foreach(key qbar qbar_first_half qbar_second_half T0 steps mean_sweeps cap_hit_fraction max_interpenetration)
  same_value("${WORK}/first/summary.json" "${out}/L_6/summary.json" ${key})
endforeach()
same_bytes("${WORK}/first" "${out}/L_6" discharge.csv perfs.tsv)
foreach(path C "runs;1;qbar")
  same_value("${WORK}/first/beverloo.json" "${out}/beverloo.json" ${path})
endforeach()
file(READ "${out}/L_6/summary.json" summary)
if(NOT summary MATCHES "\"restarted_from\": \"[^\"]*L_6/checkpoint.bin\"")
  message(FATAL_ERROR "the continued run does not say it was restarted")
endif()

# other settings: every run afresh
series(other --cap 500)
count("(reused|continued) from" "${other}" 0)
file(READ "${out}/L_6/series_run.json" record)
if(NOT record MATCHES "\"--cap\",[ \n]*\"500\"")
  message(FATAL_ERROR "the L = 6 run's record is not the new settings': ${record}")
endif()
