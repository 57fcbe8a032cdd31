# SPDX-License-Identifier: GPL-3.0-or-later
# tessera's groups on the solids catalogue against the independent brute force.
# On by default with a sampled subset (every family, every digit count; under a minute in
# Release); -DTESSERA_GROUP_CATALOGUE_FULL=ON runs every entry at 4, 5, 6 and 7 digits (tens of
# minutes: tube99 and tube100 take most of it).
option(TESSERA_GROUP_CATALOGUE_TEST "run test_group_catalogue" ON)
option(TESSERA_GROUP_CATALOGUE_FULL "test_group_catalogue on the whole catalogue at every digit count" OFF)
if(TARGET tessera_gen AND TESSERA_GROUP_CATALOGUE_TEST)
  tsr_add_test(test_group_catalogue test_group_catalogue.c catalogue_case.c brute_group.c LIBS tessera_gen TIMEOUT 900)
  target_include_directories(test_group_catalogue PRIVATE ${PROJECT_SOURCE_DIR}/bench/gen)
  if(TESSERA_GROUP_CATALOGUE_FULL)
    set_tests_properties(test_group_catalogue PROPERTIES ENVIRONMENT "${TSR_TEST_ENV};TESSERA_GROUP_CATALOGUE_FULL=1" TIMEOUT 7200)
  endif()
endif()
# Near the tolerance: the reported group is a group (closed, named by its elements, every element
# verified, no smaller than the brute force's group at half the tolerance).
if(TARGET tessera_gen)
  tsr_add_test(test_group_near_threshold test_group_near_threshold.c brute_group.c LIBS tessera_gen TIMEOUT 900)
  target_include_directories(test_group_near_threshold PRIVATE ${PROJECT_SOURCE_DIR}/bench/gen)
endif()
# `tessera-gen catalogue`: the files of the catalogue (always on: it does not depend on the fix).
if(TARGET tessera-gen)
  tsr_add_script_test(test_gen_catalogue test_gen_catalogue.sh)
endif()
