# SPDX-License-Identifier: GPL-3.0-or-later
# Shape and scene generator (bench/gen): topology, exact symmetry groups, facet errors,
# re-meshing, assemblies, and scene ground truth read back from the written files.
tsr_add_test(test_gen test_gen.c LIBS tessera_gen)
# Hierarchical scenes (bench/gen/hierarchy.c): tiles, transforms, groups, contacts, near misses
# and closed patterns of the ground truth, read back through the loaders and the tiles stage.
tsr_add_test(test_gen_hierarchy test_gen_hierarchy.c brute_group.c LIBS tessera_gen)
tsr_add_script_test(test_gen_cli test_gen_cli.sh)
