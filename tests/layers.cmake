# SPDX-License-Identifier: GPL-3.0-or-later
# The stages' layer order (CMakeLists.txt TESSERA_HOST_STAGES): no public header or host source
# includes a header of a higher stage (tests/check_layers.py; CMake's per-stage include paths
# already refuse an upward include of an internal header).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME test_layers COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.py ${PROJECT_SOURCE_DIR})
