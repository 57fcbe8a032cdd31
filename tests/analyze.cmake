# SPDX-License-Identifier: GPL-3.0-or-later
# `tessera analyze` end to end: generated scenes against their ground truth (stored meshes,
# triangle compression = optimum, lossless), X3D and GLB structure, the Khronos glTF validator,
# bad input, and the shared scenes when present.
tsr_add_script_test(test_analyze test_analyze.sh)
# --match surface: one stored mesh per congruence class, checked by the surface distance
tsr_add_script_test(test_analyze_surface test_analyze_surface.sh)
# the check tile by tile (each tile within its own tolerance, the file's rounding included) and
# its fallback (failing tiles written flat): 4-decimal copies, a duplicated surface far from the
# origin, an injected fault
tsr_add_script_test(test_analyze_check test_analyze_check.sh)
tsr_add_script_test(test_mirrors_copy test_mirrors_copy.sh)
# analyze --symmetry-compression (thesis 5.1): the catalogue, a Cs part, the furniture scene
tsr_add_script_test(test_symmetry_compression test_symmetry_compression.sh)
