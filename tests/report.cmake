# SPDX-License-Identifier: GPL-3.0-or-later
# report.html from `tessera analyze` (issue 13, point 1): the page opened in headless Chromium
# (puppeteer-core from TESSERA_NODE_MODULES, Debian chromium) from a file:// URL with the network
# cut off; screenshots in build/tests/artefacts/report/. Skips without chromium or the node
# modules unless TESSERA_REQUIRE_BROWSER=1.
tsr_add_script_test(test_report test_report.sh)
# the parts analyze does not feed yet (patterns, hierarchy, the HAG's SVG) and the argument errors
add_executable(report_html_probe report_html_probe.c)
target_include_directories(report_html_probe PRIVATE ${TESSERA_HOST_INCLUDE_DIRS})
target_link_libraries(report_html_probe PRIVATE tessera_core)
set_property(TEST test_report APPEND PROPERTY ENVIRONMENT "REPORT_HTML_PROBE=$<TARGET_FILE:report_html_probe>")
