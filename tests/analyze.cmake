# SPDX-License-Identifier: GPL-3.0-or-later
# `tessera analyze` end to end: generated scenes against their ground truth (stored meshes,
# triangle compression = optimum, lossless), X3D and GLB structure, the Khronos glTF validator,
# bad input, and the shared scenes when present.
tsr_add_script_test(test_analyze test_analyze.sh)
# --match surface: one stored mesh per congruence class, checked by the surface distance
tsr_add_script_test(test_analyze_surface test_analyze_surface.sh)
