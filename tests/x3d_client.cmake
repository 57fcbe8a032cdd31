# SPDX-License-Identifier: GPL-3.0-or-later
# The hierarchical writers on a hand-built HAG (mirrored arc, three levels), the lossless check
# through the hierarchy, and the X3D files read back by a real client (tovrmlx3d of Debian's
# view3dscene) and expanded again by tests/check_x3d_client.py.
tsr_add_test(test_export_hierarchy test_export_hierarchy.c)
tsr_add_script_test(test_x3d_client test_x3d_client.sh)
set_property(TEST test_x3d_client APPEND PROPERTY ENVIRONMENT "TESSERA_EXPORT_HIERARCHY_BIN=$<TARGET_FILE:test_export_hierarchy>")
# analyze with the hierarchy on generated hierarchical scenes (sizes against --hierarchy none)
tsr_add_script_test(test_analyze_hierarchy test_analyze_hierarchy.sh)
# test_analyze now runs local symmetries, patterns and the hierarchy on every scene (the
# Conference included): on the shared, heavily loaded 2-core machine it ran past 900 s
# (test_analyze_surface: 690 s)
set_tests_properties(test_analyze test_analyze_surface PROPERTIES TIMEOUT 1800)
