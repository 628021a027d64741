# The Contact Dynamics module's tests: exact outcomes of the Moreau-Jean step (impacts,
# inclines, static piles, chains, energy) and of the detection. One program per concept.
function(qf_contact_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE quadflow::granular GTest::gtest GTest::gtest_main
                                        $<BUILD_INTERFACE:quadflow_build_options>)
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS unit ENVIRONMENT
                       "OMP_WAIT_POLICY=passive;OMP_NUM_THREADS=1")
endfunction()

qf_contact_test(test_contact_impacts)
qf_contact_test(test_contact_incline)
qf_contact_test(test_contact_static)
qf_contact_test(test_contact_energy)
qf_contact_test(test_contact_detection)
qf_contact_test(test_contact_silo)
qf_contact_test(test_contact_cycles)
qf_contact_test(test_contact_coarse_grain)
qf_contact_test(test_contact_tree_fields)
qf_contact_test(test_contact_state)
qf_contact_test(test_contact_focus)
qf_contact_test(test_contact_colour_sweep)
target_compile_definitions(test_contact_cycles PRIVATE QF_CONTACT_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
target_compile_definitions(test_contact_state PRIVATE QF_CONTACT_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
target_compile_definitions(test_contact_focus PRIVATE QF_CONTACT_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
target_compile_definitions(test_contact_colour_sweep PRIVATE QF_CONTACT_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
