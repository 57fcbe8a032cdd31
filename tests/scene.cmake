# SPDX-License-Identifier: GPL-3.0-or-later
# The scene level (thesis ch. 8): neighbourhood graph, edge labels, transformation space,
# local symmetries.
if(TARGET tessera_gen)
  tsr_add_test(test_neighbour_graph test_neighbour_graph.c LIBS tessera_gen)
endif()
tsr_add_script_test(test_local_symmetries test_local_symmetries.sh)
tsr_add_script_test(test_local_symmetries_conference test_local_symmetries_conference.sh)
if(TARGET tessera_gen)
  tsr_add_test(test_cluster_merge test_cluster_merge.c object_level.c LIBS tessera_gen)
endif()
tsr_add_test(test_large_groups test_large_groups.c)
