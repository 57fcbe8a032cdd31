# SPDX-License-Identifier: GPL-3.0-or-later
# scene.glb imported by Blender's own glTF importer (Debian's blender): one mesh datablock per
# stored mesh, one mesh object per tile, the world-space triangles the input's (winding
# included) less what Blender's mesh validation drops, mirrored objects facing right
# (tests/blender/import_glb.py, tests/check_blender_import.py); also on the shared Conference
# scene. Skips without blender or numpy unless TESSERA_REQUIRE_BLENDER=1.
tsr_add_script_test(test_blender_import test_blender_import.sh)
