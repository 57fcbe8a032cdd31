# SPDX-License-Identifier: GPL-3.0-or-later
# Benchmark drivers (not tests: they measure, they do not assert). See bench/RESULTS.md.
add_library(tsr_bench_common STATIC peak.c)
target_include_directories(tsr_bench_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${TESSERA_HOST_INCLUDE_DIRS} ${PROJECT_SOURCE_DIR}/kernels)
target_link_libraries(tsr_bench_common PUBLIC tessera_core)
target_compile_options(tsr_bench_common PRIVATE -O3 -ffp-contract=fast)

file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.c)
foreach(src ${bench_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE tsr_bench_common)
  if(TARGET tessera_gen)
    target_link_libraries(${name} PRIVATE tessera_gen)
  endif()
endforeach()
# The symmetry-group catalogue (issue 9.1) shares its case runner and brute force with the tests.
if(TARGET bench_group_catalogue)
  target_sources(bench_group_catalogue PRIVATE ${PROJECT_SOURCE_DIR}/tests/catalogue_case.c ${PROJECT_SOURCE_DIR}/tests/brute_group.c)
  target_include_directories(bench_group_catalogue PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/bench/gen)
endif()
