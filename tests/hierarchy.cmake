# SPDX-License-Identifier: GPL-3.0-or-later
# The hierarchy of instances (thesis ch. 9): selection against a brute force, the seats of
# Fig. 9.5 / 9.9, random invariants, end-to-end losslessness on generated scenes (C); the
# hierarchy against the generator's ground truth through `tessera hierarchy` (script).
if(TARGET tessera_gen)
  tsr_add_test(test_hierarchy test_hierarchy.c object_level.c LIBS tessera_gen)
endif()
if(TARGET tessera-gen)
  tsr_add_script_test(test_hierarchy_cli test_hierarchy_cli.sh)
endif()
# The one walk of the hierarchy against an explicit-stack reference, and its index checks.
tsr_add_test(test_hierarchy_walk test_hierarchy_walk.c)
