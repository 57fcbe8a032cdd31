# SPDX-License-Identifier: GPL-3.0-or-later
# Pictures of analyze's outputs in headless Chromium: three.js draws the glTF files, X_ITE the X3D
# files, from one camera; instanced and flat must agree (tests/browser/, docs/rendering.md).
# PNGs in build/tests/artefacts/render/. Skips without chromium or the npm modules unless
# TESSERA_REQUIRE_BROWSER=1.
tsr_add_script_test(test_render test_render.sh)
set_tests_properties(test_render PROPERTIES TIMEOUT 600)
