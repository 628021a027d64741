# An outside project using the installed quadflow package, as a user's would: nothing from
# quadflow's source or build tree, only find_package on the installed prefix. It is CXX only
# on purpose, so that the package's own dependency lookups (quadflowConfig.cmake) are what
# brings in Eigen, HDF5, OpenMP and nlohmann_json.
cmake_minimum_required(VERSION 3.25)
project(quadflow_consumer LANGUAGES CXX)

find_package(quadflow CONFIG REQUIRED)

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE quadflow::quadflow quadflow::granular)
