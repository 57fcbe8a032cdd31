# SPDX-License-Identifier: GPL-3.0-or-later
# Symmetry-based compression of a stored mesh (host/instancing/symmetry_parts.c) against a brute-force reference.
tsr_add_test(test_symmetry_parts test_symmetry_parts.c)
