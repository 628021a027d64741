# libgranular: granular rheologies that plug into libquadflow's properties stage, and the
# Contact Dynamics reference (independent of the tree).
add_library(granular
  src/granular.cpp
  src/discharge.cpp
  src/rheology.cpp
  src/contact/detection.cpp
  src/contact/solver.cpp
  src/contact/colour_sweep.cpp
  src/contact/system.cpp
  src/contact/system_state.cpp
  src/contact/silo.cpp
  src/contact/coarse_grain.cpp
  src/contact/tree_fields.cpp
)
add_library(quadflow::granular ALIAS granular)
set_target_properties(granular PROPERTIES EXPORT_NAME granular OUTPUT_NAME quadflow_granular)
target_include_directories(granular PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(granular PUBLIC quadflow PRIVATE $<BUILD_INTERFACE:quadflow_build_options>)

install(TARGETS granular EXPORT quadflowTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/granular DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.hpp")

# The colour kernels give the same bits in their scalar and vector forms only if no
# multiply-add is fused (contact/colour_sweep.hpp); the vector form is compiled for
# processors that have fused multiply-adds.
set_source_files_properties(src/contact/colour_sweep.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
