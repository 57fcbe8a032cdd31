# SPDX-License-Identifier: GPL-3.0-or-later
# libFuzzer harnesses, built with -DTESSERA_FUZZ=ON and clang (CC=clang). The top level
# already compiles everything with -fsanitize=fuzzer-no-link,address,undefined; only the
# harnesses link the fuzzer's main. docs/fuzzing.md says what each one asserts.
#   CC=clang cmake -S . -B build-fuzz -DTESSERA_FUZZ=ON -DTESSERA_TESTS=OFF -DTESSERA_BENCH=OFF
#   cmake --build build-fuzz --target fuzz_all
#   cp -r tests/fuzz/corpus/obj build-fuzz/corpus-obj      (a writable copy of the seeds)
#   build-fuzz/tests/fuzz/fuzz_load_obj -max_total_time=30 build-fuzz/corpus-obj
# or scripts/fuzz-long.sh for every harness in turn.
if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "TESSERA_FUZZ needs clang (libFuzzer): configure with CC=clang")
endif()

# fuzz_load: every native format in turn (the harness before the split); fuzz_load_<format>: one
# format each, the same source with FUZZ_FORMAT_<FORMAT> defined (gltf: .gltf and .glb through Assimp)
# (the loop's "all" is fuzz_load: `if(format)` would not do, "off" is false to CMake)
set(TSR_FUZZ_LOAD_TARGETS)
foreach(format all obj ply stl off gltf)
  if(format STREQUAL "all")
    set(target fuzz_load)
  else()
    set(target fuzz_load_${format})
  endif()
  list(APPEND TSR_FUZZ_LOAD_TARGETS ${target})
  add_executable(${target} fuzz_load.c)
  if(NOT format STREQUAL "all")
    string(TOUPPER ${format} FORMAT)
    target_compile_definitions(${target} PRIVATE FUZZ_FORMAT_${FORMAT})
  endif()
  target_include_directories(${target} PRIVATE ${TESSERA_HOST_INCLUDE_DIRS})
  target_link_libraries(${target} PRIVATE tessera_core)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()

# fuzz_pipeline: generated scenes and their mutations through `tessera analyze`, in process: the
# command line's sources but main.c, and the generator library (bench/gen, tessera_gen)
if(NOT TARGET tessera_gen)
  message(FATAL_ERROR "fuzz_pipeline needs bench/gen (tessera_gen)")
endif()
set(TSR_FUZZ_CLI_SOURCES ${TESSERA_CLI_SOURCES})
list(FILTER TSR_FUZZ_CLI_SOURCES EXCLUDE REGEX "/host/cli/main\\.c$")
add_executable(fuzz_pipeline fuzz_pipeline.c ${TSR_FUZZ_CLI_SOURCES})
target_include_directories(fuzz_pipeline PRIVATE ${TESSERA_HOST_INCLUDE_DIRS} ${CMAKE_SOURCE_DIR}/host/cli)
target_link_libraries(fuzz_pipeline PRIVATE tessera_gen tessera_core)
target_link_options(fuzz_pipeline PRIVATE -fsanitize=fuzzer)

add_custom_target(fuzz_all DEPENDS ${TSR_FUZZ_LOAD_TARGETS} fuzz_pipeline)
