# SPDX-License-Identifier: GPL-3.0-or-later
# Tests: one executable per area. Each prints its random seed on failure; set
# TESSERA_TEST_SEED to replay. Exit code 77 means "skipped" (e.g. ../shared absent).
get_filename_component(TESSERA_SHARED_DEFAULT "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
set(TESSERA_SHARED_DATA "${TESSERA_SHARED_DEFAULT}" CACHE PATH "real models and scenes (optional)")

add_library(tsr_check STATIC check.c)
target_include_directories(tsr_check PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tsr_check PUBLIC m)

# The Khronos glTF validator (npm gltf-validator), installed by scripts/test.sh into
# build-node/; tests that need it skip without it unless TESSERA_REQUIRE_GLTF_VALIDATOR=1.
set(TESSERA_NODE_MODULES "${PROJECT_SOURCE_DIR}/build-node/node_modules" CACHE PATH "node_modules holding gltf-validator")

set(TSR_TEST_ENV
  "TESSERA_SHARED_DATA=${TESSERA_SHARED_DATA}"
  "TESSERA_SHARED_CACHE=${CMAKE_BINARY_DIR}/shared_cache"
  "POCL_CACHE_DIR=${CMAKE_BINARY_DIR}/pocl_cache"
  "TESSERA_CL_CACHE=${CMAKE_BINARY_DIR}/cl_cache"
  "TESSERA_BIN=$<TARGET_FILE:tessera>"
  "TESSERA_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
  "TESSERA_GEN_BIN=$<TARGET_FILE:tessera-gen>"
  "TESSERA_NODE_MODULES=${TESSERA_NODE_MODULES}"
  "TESSERA_BUILD_TYPE=${CMAKE_BUILD_TYPE}"
  "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitizer/lsan.supp:print_suppressions=0"
  "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")

# tsr_add_test(name source... [LIBS lib...])
function(tsr_add_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "LIBS" ${ARGN})
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  target_include_directories(${name} PRIVATE ${TESSERA_HOST_INCLUDE_DIRS} ${PROJECT_SOURCE_DIR}/kernels)
  target_link_libraries(${name} PRIVATE tessera_core tsr_check ${T_LIBS})
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 600)
  endif()
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${TSR_TEST_ENV}" SKIP_RETURN_CODE 77 TIMEOUT ${T_TIMEOUT})
endfunction()

# tsr_add_script_test(name script) — shell tests that drive the tessera binary
function(tsr_add_script_test name script)
  add_test(NAME ${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${script} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${TSR_TEST_ENV}" SKIP_RETURN_CODE 77 TIMEOUT 900)
endfunction()

file(GLOB tsr_test_lists RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(f ${tsr_test_lists})
  include(${CMAKE_CURRENT_SOURCE_DIR}/${f})
endforeach()

# Timeouts guard against hangs, not speed: a sanitizer build runs several times slower, so its
# timeouts are scaled (TESSERA_TEST_TIMEOUT_SCALE, default 3 with TESSERA_SANITIZE, else 1).
if(TESSERA_SANITIZE)
  set(tsr_timeout_default_scale 3)
else()
  set(tsr_timeout_default_scale 1)
endif()
set(TESSERA_TEST_TIMEOUT_SCALE ${tsr_timeout_default_scale} CACHE STRING "multiplier of every test's timeout")
if(NOT TESSERA_TEST_TIMEOUT_SCALE EQUAL 1)
  get_property(tsr_all_tests DIRECTORY PROPERTY TESTS)
  foreach(t ${tsr_all_tests})
    get_test_property(${t} TIMEOUT tsr_timeout)
    if(tsr_timeout)
      math(EXPR tsr_timeout "${tsr_timeout} * ${TESSERA_TEST_TIMEOUT_SCALE}")
      set_tests_properties(${t} PROPERTIES TIMEOUT ${tsr_timeout})
    endif()
  endforeach()
endif()
