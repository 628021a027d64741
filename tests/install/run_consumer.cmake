# ctest install.consumer: proves that an outside project can use the installed package.
#
#   cmake -DBUILD_DIR=<quadflow build> -DSOURCE_DIR=<quadflow source> [options] -P run_consumer.cmake
#
# Stages `cmake --install` of the build tree into <build>/install-stage, checks that the
# package files and every public header are there, then configures, builds and runs
# tests/install/consumer against that prefix alone. Each step stops the test with a message
# naming the step and showing its output.
#
# Options (tests/CMakeLists.txt passes them from the quadflow configuration, so that the
# consumer is built the way quadflow was):
#   CONFIG            build type / configuration
#   GENERATOR         CMake generator, MAKE_PROGRAM its build tool
#   CXX_COMPILER      the C++ compiler
#   LIBDIR INCLUDEDIR the GNUInstallDirs destinations quadflow installs to
#   EXPECTED_VERSION  quadflow's project version, which the consumer must print
#   LINK_OPTIONS      link flags the consumer needs for the archives to link (the
#                     sanitizer runtimes in the asan build), space separated
cmake_minimum_required(VERSION 3.25)

foreach(var BUILD_DIR SOURCE_DIR EXPECTED_VERSION)
  if(NOT DEFINED ${var} OR "${${var}}" STREQUAL "")
    message(FATAL_ERROR "install.consumer: -D${var}=... is required")
  endif()
endforeach()
if(NOT LIBDIR)
  set(LIBDIR lib)
endif()
if(NOT INCLUDEDIR)
  set(INCLUDEDIR include)
endif()

set(stage "${BUILD_DIR}/install-stage")
set(consumer_src "${SOURCE_DIR}/tests/install/consumer")
set(consumer_build "${BUILD_DIR}/install-consumer")
set(config_args)
if(CONFIG)
  set(config_args --config "${CONFIG}")
endif()

# Two runs of this test on one build tree (two `ctest` or `make test` at once) would delete
# each other's stage mid-build. ctest's RESOURCE_LOCK only orders tests of one ctest run, so
# the stage is also guarded by a file lock that any process respects; it is released when
# this script exits, whatever the outcome.
file(LOCK "${BUILD_DIR}/install-stage.lock" GUARD PROCESS TIMEOUT 300 RESULT_VARIABLE lock_error)
if(lock_error)
  message(FATAL_ERROR "install.consumer: could not lock ${BUILD_DIR}/install-stage.lock: ${lock_error}")
endif()

# Runs one step; on failure stops with the step's name, command and output.
function(run_step name)
  execute_process(COMMAND ${ARGN}
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  if(NOT rc EQUAL 0)
    list(JOIN ARGN " " cmd)
    message(FATAL_ERROR "install.consumer: ${name} FAILED (exit ${rc})\n"
                        "  command: ${cmd}\n${out}")
  endif()
  set(step_output "${out}" PARENT_SCOPE)
endfunction()

# A clean stage each time: files left by an earlier install must not hide one that is no
# longer installed.
file(REMOVE_RECURSE "${stage}" "${consumer_build}")

# 1. install
run_step("cmake --install into ${stage}"
  "${CMAKE_COMMAND}" --install "${BUILD_DIR}" --prefix "${stage}" ${config_args})

# 2. the package files and the headers
set(missing)
set(pkgdir "${stage}/${LIBDIR}/cmake/quadflow")
foreach(f quadflowConfig.cmake quadflowConfigVersion.cmake quadflowTargets.cmake FindMETIS.cmake)
  if(NOT EXISTS "${pkgdir}/${f}")
    list(APPEND missing "${pkgdir}/${f}")
  endif()
endforeach()
foreach(lib quadflow granular)
  file(GLOB_RECURSE headers RELATIVE "${SOURCE_DIR}/lib${lib}/include"
       "${SOURCE_DIR}/lib${lib}/include/*.hpp")
  foreach(h IN LISTS headers)
    if(NOT EXISTS "${stage}/${INCLUDEDIR}/${h}")
      list(APPEND missing "${stage}/${INCLUDEDIR}/${h}")
    endif()
  endforeach()
endforeach()
# version.hpp is generated into the build tree, so the source glob above does not see it.
set(version_hpp "${stage}/${INCLUDEDIR}/quadflow/version.hpp")
if(NOT EXISTS "${version_hpp}")
  list(APPEND missing "${version_hpp}")
endif()
if(missing)
  list(JOIN missing "\n  " missing)
  message(FATAL_ERROR "install.consumer: the install lacks:\n  ${missing}")
endif()
file(READ "${version_hpp}" version_text)
if(NOT version_text MATCHES "#define QUADFLOW_VERSION \"${EXPECTED_VERSION}\"")
  message(FATAL_ERROR "install.consumer: ${version_hpp} does not define QUADFLOW_VERSION "
                      "\"${EXPECTED_VERSION}\" (not configured?)")
endif()
file(GLOB_RECURSE templates "${stage}/*.in")
if(templates)
  message(FATAL_ERROR "install.consumer: templates were installed: ${templates}")
endif()

# 3. configure the consumer on the stage alone. The stage comes first in the search and
# the package registries are off, so a quadflow installed elsewhere on the machine (make
# install into /usr/local) cannot stand in for it; quadflow_DIR is checked below anyway.
set(gen_args)
if(GENERATOR)
  list(APPEND gen_args -G "${GENERATOR}")
endif()
if(MAKE_PROGRAM)
  list(APPEND gen_args "-DCMAKE_MAKE_PROGRAM=${MAKE_PROGRAM}")
endif()
if(CXX_COMPILER)
  list(APPEND gen_args "-DCMAKE_CXX_COMPILER=${CXX_COMPILER}")
endif()
if(CONFIG)
  list(APPEND gen_args "-DCMAKE_BUILD_TYPE=${CONFIG}")
endif()
run_step("configure the consumer (find_package(quadflow) on the stage)"
  "${CMAKE_COMMAND}" -S "${consumer_src}" -B "${consumer_build}" ${gen_args}
  "-DCMAKE_PREFIX_PATH=${stage}"
  -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF
  -DCMAKE_FIND_USE_SYSTEM_PACKAGE_REGISTRY=OFF
  "-DCMAKE_EXE_LINKER_FLAGS=${LINK_OPTIONS}")

file(STRINGS "${consumer_build}/CMakeCache.txt" found_dir REGEX "^quadflow_DIR:")
string(REGEX REPLACE "^[^=]*=" "" found_dir "${found_dir}")
file(REAL_PATH "${pkgdir}" want_dir)
if(found_dir)
  file(REAL_PATH "${found_dir}" found_dir)
endif()
if(NOT found_dir STREQUAL want_dir)
  message(FATAL_ERROR "install.consumer: the consumer found quadflow in '${found_dir}', "
                      "not in the stage ${want_dir}")
endif()

# 4. build
run_step("build the consumer" "${CMAKE_COMMAND}" --build "${consumer_build}" ${config_args})

# 5. run: the executable is in the build dir, or in its per-configuration subdirectory
# with multi-configuration generators.
set(exe)
foreach(candidate "${consumer_build}/consumer" "${consumer_build}/${CONFIG}/consumer")
  if(EXISTS "${candidate}" AND NOT IS_DIRECTORY "${candidate}")
    set(exe "${candidate}")
    break()
  endif()
endforeach()
if(NOT exe)
  message(FATAL_ERROR "install.consumer: the consumer built, but no executable is in ${consumer_build}")
endif()
run_step("run the consumer" "${exe}")
message("${step_output}")
foreach(expected "leaves 7" "leaf cells 448" "version ${EXPECTED_VERSION}")
  string(FIND "${step_output}" "${expected}\n" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "install.consumer: the consumer's output lacks '${expected}'")
  endif()
endforeach()
message("install.consumer: the installed package works (stage ${stage})")
