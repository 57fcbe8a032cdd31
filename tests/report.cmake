# SPDX-License-Identifier: GPL-3.0-or-later
# report.html from `tessera analyze` (issue 13, point 1): the page opened in headless Chromium
# (puppeteer-core from TESSERA_NODE_MODULES, Debian chromium) from a file:// URL with the network
# cut off; screenshots in build/tests/artefacts/report/. Skips without chromium or the node
# modules unless TESSERA_REQUIRE_BROWSER=1.
tsr_add_script_test(test_report test_report.sh)
