include(GoogleTest)

# One GoogleTest program per concept; ctest sees each test case.
function(qf_unit_test name)
  add_executable(${name} unit/${name}.cpp)
  target_link_libraries(${name} PRIVATE quadflow::quadflow GTest::gtest GTest::gtest_main
                                        $<BUILD_INTERFACE:quadflow_build_options>)
  # ctest runs two test programs at once on two cores: one thread each (a second thread
  # would wait at every barrier for the core the other program holds: a 12-s test took
  # 53 s so). The tests of thread independence set their thread counts themselves.
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS unit ENVIRONMENT
                       "OMP_WAIT_POLICY=passive;OMP_NUM_THREADS=1")
endfunction()

qf_unit_test(test_key)
qf_unit_test(test_topology)
qf_unit_test(test_tree)
qf_unit_test(test_ghosts)
qf_unit_test(test_poisson)
qf_unit_test(test_viscosity)
qf_unit_test(test_galerkin)
qf_unit_test(test_level0_lu)
qf_unit_test(test_projection)
qf_unit_test(test_advection)
qf_unit_test(test_cavity)
qf_unit_test(test_taylor_green)
qf_unit_test(test_viscous_manufactured)
qf_unit_test(test_layered_couette)
qf_unit_test(test_poiseuille)
qf_unit_test(test_solid)
qf_unit_test(test_open_boundary)
qf_unit_test(test_restart)
qf_unit_test(test_wavelet)
# published data the tests compare against
target_compile_definitions(test_cavity PRIVATE QF_REFERENCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/reference")
qf_unit_test(test_snapshot)
# the test opens the files with the HDF5 API too, to check what a viewer would read
target_link_libraries(test_snapshot PRIVATE hdf5::hdf5)
qf_unit_test(test_vof_geometry)
qf_unit_test(test_vof)
qf_unit_test(test_vof_cases)
qf_unit_test(test_two_phase)
qf_unit_test(test_dam_break)
target_compile_definitions(test_dam_break PRIVATE QF_REFERENCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/reference")
# libgranular's laws on libquadflow's rheology interface, and the Bagnold flow they verify
qf_unit_test(test_rheology)
target_link_libraries(test_rheology PRIVATE quadflow::granular)
qf_unit_test(test_bagnold)
target_link_libraries(test_bagnold PRIVATE quadflow::granular)
qf_unit_test(test_bingham)
target_link_libraries(test_bingham PRIVATE quadflow::granular)
# the bingham program's bad input: exit code 1, one line, nothing written
add_test(NAME bingham.bad_input
  COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:bingham> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/bingham_bad_input
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/bingham_bad_input.cmake)
set_tests_properties(bingham.bad_input PROPERTIES LABELS unit TIMEOUT 60)
qf_unit_test(test_bagnold_air)
target_link_libraries(test_bagnold_air PRIVATE quadflow::granular)
qf_unit_test(test_column)
target_link_libraries(test_column PRIVATE quadflow::granular)
add_test(NAME column.bad_input
  COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:column> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/column_bad_input
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/column_bad_input.cmake)
set_tests_properties(column.bad_input PROPERTIES LABELS unit TIMEOUT 60)
# a heap below its angle of repose under air: it creeps only
qf_unit_test(test_heap)
target_link_libraries(test_heap PRIVATE quadflow::granular)
# the continuum silo, small and coarse, and its program's bad input
qf_unit_test(test_silo)
target_link_libraries(test_silo PRIVATE quadflow::granular)
add_test(NAME silo.bad_input
  COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:silo> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/silo_bad_input
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/silo_bad_input.cmake)
set_tests_properties(silo.bad_input PROPERTIES LABELS unit TIMEOUT 60)
add_test(NAME silo_discrete.bad_input
  COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:silo_discrete>
          -DWORK=${CMAKE_CURRENT_BINARY_DIR}/silo_discrete_bad_input
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/silo_discrete_bad_input.cmake)
set_tests_properties(silo_discrete.bad_input PROPERTIES LABELS unit TIMEOUT 60)
add_test(NAME silo_discrete.fields
  COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:silo_discrete>
          -DWORK=${CMAKE_CURRENT_BINARY_DIR}/silo_discrete_fields
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/silo_discrete_fields.cmake)
set_tests_properties(silo_discrete.fields PROPERTIES LABELS unit TIMEOUT 60)
add_test(NAME silo_discrete.restart
  COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:silo_discrete>
          -DWORK=${CMAKE_CURRENT_BINARY_DIR}/silo_discrete_restart
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/silo_discrete_restart.cmake)
set_tests_properties(silo_discrete.restart PROPERTIES LABELS unit TIMEOUT 60)
# the Beverloo series driver resumes a stopped series (scripts/beverloo.py; the standard
# library only, without its plot); two runs at a time, one thread each
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME beverloo.resume
    COMMAND ${CMAKE_COMMAND} -DPYTHON=${Python3_EXECUTABLE} -DSCRIPT=${PROJECT_SOURCE_DIR}/scripts/beverloo.py
            -DSILO=$<TARGET_FILE:silo> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/beverloo_resume
            -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/beverloo_resume.cmake)
  set_tests_properties(beverloo.resume PROPERTIES LABELS unit TIMEOUT 120 PROCESSORS 2)
else()
  message(STATUS "no Python 3 interpreter: the test beverloo.resume is left out")
endif()
# The restart tests run the silo on 2 threads: they take both cores (PROCESSORS 2), so that
# ctest starts nothing beside them. With two such tests side by side, 4 threads on 2 cores,
# each barrier waited for a descheduled thread: in CI a 3-s test took 119 s and a 4.5-s one
# timed out at 120 s.
add_test(NAME silo.restart
  COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:silo> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/silo_restart
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/silo_restart.cmake)
set_tests_properties(silo.restart PROPERTIES LABELS unit TIMEOUT 120 PROCESSORS 2
                     ENVIRONMENT OMP_WAIT_POLICY=passive)
add_test(NAME silo.restart_exit_box
  COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:silo> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/silo_restart_exit_box
          -DEXTRA=--exit-box -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/silo_restart.cmake)
set_tests_properties(silo.restart_exit_box PROPERTIES LABELS unit TIMEOUT 120 PROCESSORS 2
                     ENVIRONMENT OMP_WAIT_POLICY=passive)

# libgranular's Contact Dynamics module
add_subdirectory(contact)

# Long physics validations: make validate (ctest label "validate"), not make test
add_executable(test_cavity_128 validate/test_cavity_128.cpp)
target_link_libraries(test_cavity_128 PRIVATE quadflow::quadflow GTest::gtest GTest::gtest_main
                                              $<BUILD_INTERFACE:quadflow_build_options>)
target_compile_definitions(test_cavity_128 PRIVATE QF_REFERENCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/reference")
gtest_discover_tests(test_cavity_128 DISCOVERY_MODE PRE_TEST PROPERTIES LABELS validate TIMEOUT 3600
                     ENVIRONMENT OMP_WAIT_POLICY=passive)

add_executable(test_dam_break_64 validate/test_dam_break_64.cpp)
target_link_libraries(test_dam_break_64 PRIVATE quadflow::quadflow GTest::gtest GTest::gtest_main
                                                $<BUILD_INTERFACE:quadflow_build_options>)
gtest_discover_tests(test_dam_break_64 DISCOVERY_MODE PRE_TEST PROPERTIES LABELS validate TIMEOUT 3600
                     ENVIRONMENT "OMP_WAIT_POLICY=passive;OMP_NUM_THREADS=1")

add_executable(test_column_validate validate/test_column_validate.cpp)
target_link_libraries(test_column_validate PRIVATE quadflow::granular GTest::gtest GTest::gtest_main
                                                   $<BUILD_INTERFACE:quadflow_build_options>)
gtest_discover_tests(test_column_validate DISCOVERY_MODE PRE_TEST PROPERTIES LABELS validate TIMEOUT 7200
                     ENVIRONMENT "OMP_WAIT_POLICY=passive;OMP_NUM_THREADS=1")

# The installed package as an outside project sees it: install into <build>/install-stage,
# then configure, build and run tests/install/consumer against it (run_consumer.cmake). The
# consumer gets quadflow's generator, compiler and configuration, and the link options of
# quadflow's own executables: in the asan build the installed archives are instrumented
# and cannot link without the sanitizer runtimes. RESOURCE_LOCK keeps any other test that
# writes the stage from running at the same time.
add_test(NAME install.consumer
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DCONFIG=$<CONFIG> "-DGENERATOR=${CMAKE_GENERATOR}" -DMAKE_PROGRAM=${CMAKE_MAKE_PROGRAM}
    -DCXX_COMPILER=${CMAKE_CXX_COMPILER} -DEXPECTED_VERSION=${PROJECT_VERSION}
    -DLIBDIR=${CMAKE_INSTALL_LIBDIR} -DINCLUDEDIR=${CMAKE_INSTALL_INCLUDEDIR}
    "-DLINK_OPTIONS=$<JOIN:$<TARGET_PROPERTY:quadflow_build_options,INTERFACE_LINK_OPTIONS>, >"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install/run_consumer.cmake)
set_tests_properties(install.consumer PROPERTIES
  LABELS install RESOURCE_LOCK quadflow_install_stage TIMEOUT 600)

add_executable(test_silo_validate validate/test_silo_validate.cpp)
target_link_libraries(test_silo_validate PRIVATE quadflow::granular GTest::gtest GTest::gtest_main
                                                 $<BUILD_INTERFACE:quadflow_build_options>)
gtest_discover_tests(test_silo_validate DISCOVERY_MODE PRE_TEST PROPERTIES LABELS validate TIMEOUT 7200
                     ENVIRONMENT OMP_WAIT_POLICY=passive)
