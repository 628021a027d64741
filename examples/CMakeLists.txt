# Example programs: one physical case each, built as build/examples/NAME.
add_executable(cavity cavity/cavity.cpp)
target_link_libraries(cavity PRIVATE quadflow::quadflow nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus
                                     $<BUILD_INTERFACE:quadflow_build_options>)
set_target_properties(cavity PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/examples)

add_executable(silo_discrete silo_discrete/silo_discrete.cpp)
target_link_libraries(silo_discrete PRIVATE quadflow::granular nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus
                                            $<BUILD_INTERFACE:quadflow_build_options>)
set_target_properties(silo_discrete PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/examples)

add_executable(bagnold bagnold/bagnold.cpp)
target_link_libraries(bagnold PRIVATE quadflow::granular nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus
                                      $<BUILD_INTERFACE:quadflow_build_options>)
set_target_properties(bagnold PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/examples)

add_executable(bingham bingham/bingham.cpp)
target_link_libraries(bingham PRIVATE quadflow::granular nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus
                                      $<BUILD_INTERFACE:quadflow_build_options>)
set_target_properties(bingham PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/examples)

add_executable(silo silo/silo.cpp)
target_link_libraries(silo PRIVATE quadflow::granular nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus
                                   $<BUILD_INTERFACE:quadflow_build_options>)
set_target_properties(silo PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/examples)

add_executable(column column/column.cpp)
target_link_libraries(column PRIVATE quadflow::granular nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus
                                     $<BUILD_INTERFACE:quadflow_build_options>)
set_target_properties(column PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/examples)
