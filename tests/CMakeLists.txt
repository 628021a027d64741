include(GoogleTest)

# One GoogleTest program per concept; ctest sees each test case.
function(qf_unit_test name)
  add_executable(${name} unit/${name}.cpp)
  target_link_libraries(${name} PRIVATE quadflow::quadflow GTest::gtest GTest::gtest_main
                                        $<BUILD_INTERFACE:quadflow_build_options>)
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS unit)
endfunction()

qf_unit_test(test_key)
qf_unit_test(test_topology)
qf_unit_test(test_ghosts)
