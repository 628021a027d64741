add_executable(bench_tree bench_tree.cpp)
target_link_libraries(bench_tree PRIVATE quadflow::quadflow nlohmann_json::nlohmann_json
                                         $<BUILD_INTERFACE:quadflow_build_options>)
