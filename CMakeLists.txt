cmake_minimum_required(VERSION 3.25)
project(quadflow VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Granular flow as a continuum on adaptive quadtrees")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(QF_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(QF_NATIVE "Tune for this machine's processor (-march=native)" OFF)
option(QF_BUILD_TESTS "Build the test suite" ON)
option(QF_BUILD_BENCHMARKS "Build the benchmark programs" ON)

# Dependencies: Debian packages only, found the CMake way. (C is enabled because FindHDF5
# test-compiles a C program.)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(METIS REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(nlohmann_json 3 REQUIRED)
find_package(tomlplusplus 3 REQUIRED)

include(QuadflowWarnings)

add_subdirectory(libquadflow)
add_subdirectory(libgranular)
add_subdirectory(examples)

if(QF_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(QF_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(benchmarks)
endif()

# The installable package: find_package(quadflow CONFIG) gives quadflow::quadflow and
# quadflow::granular.
install(EXPORT quadflowTargets NAMESPACE quadflow::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/quadflow)
configure_package_config_file(cmake/quadflowConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/quadflowConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/quadflow)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/quadflowConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/quadflowConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/quadflowConfigVersion.cmake
              cmake/FindMETIS.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/quadflow)
