# SPDX-License-Identifier: GPL-3.0-or-later
# libFuzzer harnesses, built with -DTESSERA_FUZZ=ON and clang (CC=clang). The top level
# already compiles everything with -fsanitize=fuzzer-no-link,address,undefined; only the
# harness links the fuzzer's main.
#   CC=clang cmake -S . -B build-fuzz -DTESSERA_FUZZ=ON -DTESSERA_TESTS=OFF -DTESSERA_BENCH=OFF
#   cmake --build build-fuzz --target fuzz_load
#   tests/fuzz/make_corpus.sh build-fuzz/corpus
#   build-fuzz/tests/fuzz/fuzz_load -max_total_time=30 build-fuzz/corpus
if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "TESSERA_FUZZ needs clang (libFuzzer): configure with CC=clang")
endif()

add_executable(fuzz_load fuzz_load.c)
target_include_directories(fuzz_load PRIVATE ${TESSERA_HOST_INCLUDE_DIRS})
target_link_libraries(fuzz_load PRIVATE tessera_core)
target_link_options(fuzz_load PRIVATE -fsanitize=fuzzer)
