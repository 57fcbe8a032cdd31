# SPDX-License-Identifier: GPL-3.0-or-later
# Shape and scene generator (bench/gen): topology, exact symmetry groups, facet errors,
# re-meshing, assemblies, and scene ground truth read back from the written files.
tsr_add_test(test_gen test_gen.c LIBS tessera_gen)
