# SPDX-License-Identifier: GPL-3.0-or-later
# report.html from `tessera analyze`: the page opened in headless Chromium
# (puppeteer-core from TESSERA_NODE_MODULES, Debian chromium) from a file:// URL with the network
# cut off; screenshots in build/tests/artefacts/report/. Skips without chromium or the node
# modules unless TESSERA_REQUIRE_BROWSER=1.
tsr_add_script_test(test_report test_report.sh)
tsr_add_script_test(test_report_conference test_report_conference.sh)
# the parts analyze does not feed yet (patterns, hierarchy, the HAG's SVG) and the argument errors
add_executable(report_html_probe report_html_probe.c)
target_include_directories(report_html_probe PRIVATE ${TESSERA_HOST_INCLUDE_DIRS})
target_link_libraries(report_html_probe PRIVATE tessera_core)
set_property(TEST test_report APPEND PROPERTY ENVIRONMENT "REPORT_HTML_PROBE=$<TARGET_FILE:report_html_probe>")
# the same probe linked against an empty three.js (the member of tessera_core that holds it is
# then not pulled from the archive): the report without its 3D view, as a build without three.min.js
set(tsr_no_three ${CMAKE_CURRENT_BINARY_DIR}/tsr_no_three_js.c)
add_custom_command(OUTPUT ${tsr_no_three}
  COMMAND ${CMAKE_COMMAND} -DINPUT= -DOUTPUT=${tsr_no_three} -DSYMBOL=tsr_three_js -P ${PROJECT_SOURCE_DIR}/cmake/embed_file.cmake
  DEPENDS ${PROJECT_SOURCE_DIR}/cmake/embed_file.cmake)
add_executable(report_html_probe_no3d report_html_probe.c ${tsr_no_three})
target_include_directories(report_html_probe_no3d PRIVATE ${TESSERA_HOST_INCLUDE_DIRS})
target_link_libraries(report_html_probe_no3d PRIVATE tessera_core)
set_property(TEST test_report APPEND PROPERTY ENVIRONMENT "REPORT_HTML_PROBE_NO3D=$<TARGET_FILE:report_html_probe_no3d>")
