# The silo_discrete program's fields on the quadtree: a small silo (W = H = 10 d, 94 grains)
# run to t = 2 with the fields at t = 1 writes fields_t1.h5 and its XDMF sidecar beside the
# grid's CSV files, and summary.json gives the tree's leaf cells (between the root cells'
# and the finest cells' counts) and that the adaptation converged.
#   cmake -DPROGRAM=<build/examples/silo_discrete> -DWORK=<scratch dir> -P silo_discrete_fields.cmake
file(REMOVE_RECURSE "${WORK}")
execute_process(COMMAND "${PROGRAM}" --W 10 --H 10 --L 4 --end 2 --fields 1 --out "${WORK}"
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "silo_discrete exited with ${rc}: ${err}")
endif()
foreach(name fields_t1.csv fields_t1.h5 fields_t1.xmf pressure7_t1.csv profiles_t1.csv summary.json)
  if(NOT EXISTS "${WORK}/${name}")
    message(FATAL_ERROR "silo_discrete wrote no ${name}")
  endif()
endforeach()
file(READ "${WORK}/summary.json" summary)
string(JSON entry GET "${summary}" fields 0)
string(JSON leaves GET "${entry}" tree_leaf_cells)
string(JSON finest GET "${entry}" tree_finest_cell)
string(JSON converged GET "${entry}" tree_adapted)
# W = 10: one root box of 10 d over two boxes up (the top at 12 d), root cells of 1.25 d,
# which are also the finest (the largest W / 2^L not above 2 d, L at least the root's 3)
if(NOT finest EQUAL 1.25 OR NOT leaves EQUAL 128 OR NOT converged)
  message(FATAL_ERROR "fields tree: finest cell ${finest}, ${leaves} leaf cells, converged ${converged}")
endif()
message(STATUS "fields_t1.h5: ${leaves} leaf cells of ${finest} d")
