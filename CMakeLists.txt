# SPDX-License-Identifier: GPL-3.0-or-later
cmake_minimum_required(VERSION 3.20)
project(tessera VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "build type" FORCE)
endif()

option(TESSERA_OPENCL   "build the OpenCL device path (the C reference path is always built)" ON)
option(TESSERA_TESTS    "build the tests" ON)
option(TESSERA_BENCH    "build the benchmark drivers" ON)
option(TESSERA_FUZZ     "build the libFuzzer harnesses (needs clang)" OFF)
# TESSERA_MPI (below, by the tessera executable): auto-detected, off when MPI is absent
set(TESSERA_SANITIZE "" CACHE STRING "sanitizers to build with, e.g. address,undefined")
set(TESSERA_NATIVE ON CACHE BOOL "tune the host code for this CPU (-march=native)")

find_package(PkgConfig REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS C)
find_package(Threads REQUIRED)
pkg_check_modules(ASSIMP REQUIRED IMPORTED_TARGET assimp)
pkg_check_modules(FLANN REQUIRED IMPORTED_TARGET flann)
pkg_check_modules(CJSON REQUIRED IMPORTED_TARGET libcjson)
if(TESSERA_OPENCL)
  find_package(OpenCL REQUIRED)
endif()
# Cliquer (Debian libcliquer-dev, in scripts/debian-packages.txt): exact maximum (weighted)
# independent sets of the scene stages. Required; the package ships no pkg-config file.
find_path(CLIQUER_INCLUDE_DIR cliquer/cliquer.h REQUIRED)
find_library(CLIQUER_LIBRARY cliquer REQUIRED)

add_compile_options(-Wall -Wextra -Wshadow -Wno-unused-parameter -D_GNU_SOURCE)
if(TESSERA_NATIVE AND NOT TESSERA_FUZZ)
  add_compile_options(-march=native)
endif()
if(TESSERA_SANITIZE)
  add_compile_options(-fsanitize=${TESSERA_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${TESSERA_SANITIZE})
endif()
if(TESSERA_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  # the Debug fuzz build at -O1 (libFuzzer's advice): at -O0 one fuzz_pipeline run took 2-3 s
  add_compile_options($<$<CONFIG:Debug>:-O1>)
  add_link_options(-fsanitize=address,undefined)
endif()

# ---- kernels: real .cl files embedded at build time -------------------------------------
file(GLOB TESSERA_KERNEL_FILES RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/kernels/*.cl ${CMAKE_CURRENT_SOURCE_DIR}/kernels/*.h)
set(embedded_sources)
foreach(kfile ${TESSERA_KERNEL_FILES})
  get_filename_component(kname ${kfile} NAME)
  string(MAKE_C_IDENTIFIER "tsr_src_${kname}" ksym)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/embedded/${ksym}.c)
  add_custom_command(OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/embedded
    COMMAND ${CMAKE_COMMAND} -DINPUT=${CMAKE_CURRENT_SOURCE_DIR}/${kfile} -DOUTPUT=${out}
            -DSYMBOL=${ksym} -DNAME=${kfile} -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_kernel.cmake
    DEPENDS ${kfile} cmake/embed_kernel.cmake
    COMMENT "embedding ${kfile}")
  list(APPEND embedded_sources ${out})
endforeach()

# ---- report.html: three.js and the viewer embedded at build time ------------------------
# tessera analyze writes a self-contained report.html (host/writers/report_html.c) holding three.js
# (npm three@0.149.0, build/three.min.js) and its viewer (host/writers/report_view.js) inline. Every
# build embeds it unless told not to (TESSERA_REPORT_3D=OFF): when three.min.js is missing at the
# default place, the configure step fetches the pinned npm packages (scripts/setup-node.sh), and
# when it still cannot find it, it stops with the command to run.
option(TESSERA_REPORT_3D "embed three.js so that report.html has its 3D view" ON)
set(TESSERA_NODE_MODULES "${PROJECT_SOURCE_DIR}/build-node/node_modules" CACHE PATH
  "node_modules holding three, puppeteer-core and gltf-validator")
set(TESSERA_THREE_JS "" CACHE FILEPATH
  "three.min.js embedded in report.html (empty: TESSERA_NODE_MODULES/three/build/three.min.js)")
set(tsr_three_js "")
if(TESSERA_REPORT_3D)
  set(tsr_three_js "${TESSERA_THREE_JS}")
  if(NOT tsr_three_js)
    set(tsr_three_js "${TESSERA_NODE_MODULES}/three/build/three.min.js")
    if(NOT EXISTS "${tsr_three_js}" AND TESSERA_NODE_MODULES STREQUAL "${PROJECT_SOURCE_DIR}/build-node/node_modules")
      message(STATUS "report.html: ${tsr_three_js} missing: fetching the pinned npm packages (scripts/setup-node.sh)")
      execute_process(COMMAND bash "${PROJECT_SOURCE_DIR}/scripts/setup-node.sh" RESULT_VARIABLE tsr_setup_node_rc)
    endif()
  endif()
  string(CONCAT tsr_fix "run 'bash scripts/setup-node.sh' in ${PROJECT_SOURCE_DIR} (it needs npm: 'bash scripts/setup-debian.sh' "
              "installs it), or set TESSERA_THREE_JS to a three.min.js of three@0.149.0, or configure with "
              "-DTESSERA_REPORT_3D=OFF to build without the report's 3D view")
  if(NOT EXISTS "${tsr_three_js}" OR IS_DIRECTORY "${tsr_three_js}")
    message(FATAL_ERROR "report.html: three.min.js not found at '${tsr_three_js}': ${tsr_fix}")
  endif()
  file(READ "${tsr_three_js}" tsr_three_text)
  string(TOLOWER "${tsr_three_text}" tsr_three_text)
  string(FIND "${tsr_three_text}" "</script" tsr_three_close)
  unset(tsr_three_text)
  if(NOT tsr_three_close EQUAL -1)
    message(FATAL_ERROR "report.html: ${tsr_three_js} contains '</script' and cannot be inlined: ${tsr_fix}")
  endif()
  message(STATUS "report.html: 3D view with ${tsr_three_js}")
else()
  message(STATUS "report.html: TESSERA_REPORT_3D=OFF: analyze writes report.html without the 3D view, and says so")
endif()
# the chosen path in a file rewritten only when it changes, so that the embedding reruns then
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/embedded/tsr_three_js.path CONTENT "${tsr_three_js}\n")
foreach(pair "tsr_three_js|${tsr_three_js}" "tsr_report_view_js|${CMAKE_CURRENT_SOURCE_DIR}/host/writers/report_view.js")
  string(REPLACE "|" ";" pair "${pair}")
  list(GET pair 0 esym)
  list(LENGTH pair plen)
  set(efile "")
  if(plen GREATER 1)
    list(GET pair 1 efile)
  endif()
  set(out ${CMAKE_CURRENT_BINARY_DIR}/embedded/${esym}.c)
  add_custom_command(OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/embedded
    COMMAND ${CMAKE_COMMAND} "-DINPUT=${efile}" -DOUTPUT=${out} -DSYMBOL=${esym} -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_file.cmake
    DEPENDS ${efile} cmake/embed_file.cmake ${CMAKE_CURRENT_BINARY_DIR}/embedded/tsr_three_js.path
    COMMENT "embedding ${esym} for report.html")
  list(APPEND embedded_sources ${out})
endforeach()

# ---- the library ------------------------------------------------------------------------
# host/ has one folder per pipeline stage (host/cli holds the command-line program), listed
# here lowest first. Each stage compiles with the include paths of its own folder and of the
# stages below it only, so an upward include of an internal header does not build;
# tests/check_layers.py checks the same order for the public headers (include/tessera).
set(TESSERA_HOST_STAGES common cl solvers loaders tiles moments symmetry instancing local patterns hierarchy
  writers pipeline)
set(TESSERA_HOST_INCLUDE_DIRS)
set(TESSERA_STAGE_OBJECTS)
foreach(stage ${TESSERA_HOST_STAGES})
  file(GLOB stage_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/host/${stage}/*.c)
  if(TESSERA_FUZZ AND NOT stage STREQUAL "loaders")
    # the numeric stages without libFuzzer's comparison tracing (their compares are loop counters
    # and tolerances, no token an input could hold): with it, a 392-triangle fuzz_pipeline run
    # spent 70 % of its 9 s in __sanitizer_cov_trace_cmp*; the loaders keep it
    set_source_files_properties(${stage_sources} PROPERTIES COMPILE_OPTIONS -fno-sanitize-coverage=trace-cmp)
  endif()
  list(APPEND TESSERA_HOST_INCLUDE_DIRS ${CMAKE_CURRENT_SOURCE_DIR}/host/${stage})
  add_library(tessera_${stage} OBJECT ${stage_sources})
  target_include_directories(tessera_${stage} PRIVATE include ${TESSERA_HOST_INCLUDE_DIRS} kernels ${CLIQUER_INCLUDE_DIR})
  target_link_libraries(tessera_${stage} PRIVATE PkgConfig::ASSIMP PkgConfig::FLANN PkgConfig::CJSON OpenMP::OpenMP_C
    Threads::Threads)
  if(TESSERA_OPENCL)
    target_compile_definitions(tessera_${stage} PRIVATE TESSERA_HAVE_OPENCL=1 CL_TARGET_OPENCL_VERSION=120)
    target_link_libraries(tessera_${stage} PRIVATE OpenCL::OpenCL)
  endif()
  list(APPEND TESSERA_STAGE_OBJECTS $<TARGET_OBJECTS:tessera_${stage}>)
endforeach()
add_library(tessera_core STATIC ${TESSERA_STAGE_OBJECTS} ${embedded_sources})
target_include_directories(tessera_core PUBLIC include)
target_link_libraries(tessera_core PUBLIC PkgConfig::ASSIMP PkgConfig::FLANN PkgConfig::CJSON
  OpenMP::OpenMP_C Threads::Threads m)
target_link_libraries(tessera_core PUBLIC ${CLIQUER_LIBRARY})
if(TESSERA_OPENCL)
  target_compile_definitions(tessera_core PUBLIC TESSERA_HAVE_OPENCL=1 CL_TARGET_OPENCL_VERSION=120)
  target_link_libraries(tessera_core PUBLIC OpenCL::OpenCL)
endif()

file(GLOB TESSERA_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/host/cli/*.c)
add_executable(tessera ${TESSERA_CLI_SOURCES})
target_include_directories(tessera PRIVATE ${TESSERA_HOST_INCLUDE_DIRS})
target_link_libraries(tessera PRIVATE tessera_core)
# MPI for `tessera batch` under mpirun/srun (Debian libopenmpi-dev): on when found, unless
# -DTESSERA_MPI=OFF; -DTESSERA_MPI=ON without MPI is an error. Only the executable links it.
if(NOT DEFINED TESSERA_MPI)
  find_package(MPI QUIET COMPONENTS C)
  set(TESSERA_MPI ${MPI_C_FOUND} CACHE BOOL "spread `tessera batch` over MPI ranks (auto-detected)")
endif()
if(TESSERA_MPI)
  find_package(MPI REQUIRED COMPONENTS C)
  target_compile_definitions(tessera PRIVATE TESSERA_HAVE_MPI=1)
  target_link_libraries(tessera PRIVATE MPI::MPI_C)
  message(STATUS "tessera batch: MPI ${MPI_C_VERSION} (${MPIEXEC_EXECUTABLE})")
else()
  message(STATUS "tessera batch: built without MPI")
endif()

# ---- tests, benchmarks, fuzzing ---------------------------------------------------------
if((TESSERA_TESTS OR TESSERA_BENCH OR TESSERA_FUZZ) AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/gen/CMakeLists.txt)
  add_subdirectory(bench/gen)  # shape and scene generator, shared by tests, benchmarks and fuzz_pipeline
endif()
if(TESSERA_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TESSERA_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
if(TESSERA_FUZZ AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz/CMakeLists.txt)
  add_subdirectory(tests/fuzz)
endif()
