# libquadflow: the adaptive quadtree, its fields and boundary conditions, and their I/O.
configure_file(include/quadflow/version.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/include/quadflow/version.hpp @ONLY)

add_library(quadflow
  src/galerkin.cpp
  src/poisson.cpp
  src/projection.cpp
  src/advection.cpp
  src/navier_stokes.cpp
  src/rheology.cpp
  src/snapshot.cpp
  src/viscosity.cpp
  src/vof.cpp
  src/two_phase.cpp
  src/wavelet.cpp
  src/aligned.cpp
  src/coarse.cpp
  src/level0_lu.cpp
  src/tree.cpp
  src/version.cpp
)
add_library(quadflow::quadflow ALIAS quadflow)
set_target_properties(quadflow PROPERTIES EXPORT_NAME quadflow OUTPUT_NAME quadflow)
target_include_directories(quadflow PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(quadflow PUBLIC cxx_std_20)
target_link_libraries(quadflow
  PUBLIC OpenMP::OpenMP_CXX Eigen3::Eigen
  PRIVATE hdf5::hdf5 $<BUILD_INTERFACE:quadflow_build_options>)

install(TARGETS quadflow EXPORT quadflowTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/quadflow DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.hpp")
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/include/quadflow/version.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/quadflow)
