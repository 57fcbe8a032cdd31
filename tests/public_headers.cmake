# SPDX-License-Identifier: GPL-3.0-or-later
# The public headers: each compiles on its own (one translation unit per header, in C11 with
# the project's warnings), and tessera/tessera.h includes every one of them (its translation unit
# fails with #error for a header it lacks). Generated from the headers present, so a new header
# is covered without editing this file; a failure is a build error of test_public_headers.
file(GLOB tsr_public_headers RELATIVE ${PROJECT_SOURCE_DIR}/include/tessera CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/include/tessera/*.h)
set(tsr_header_sources "")
set(tsr_umbrella "#include \"tessera/tessera.h\"\n#include <stdio.h>\n")
foreach(h ${tsr_public_headers})
  string(REGEX REPLACE "\\.h$" "" stem "${h}")
  set(src "${CMAKE_CURRENT_BINARY_DIR}/public_header_${stem}.c")
  file(CONFIGURE OUTPUT "${src}" CONTENT "#include \"tessera/${h}\"\n#include \"tessera/${h}\" /* twice: the guard works */\nint tsr_public_header_${stem}_compiles;\n")
  list(APPEND tsr_header_sources "${src}")
  if(NOT h STREQUAL "tessera.h")
    string(TOUPPER "${stem}" guard)
    string(APPEND tsr_umbrella "#ifndef TESSERA_${guard}_H\n#error \"tessera/tessera.h does not include tessera/${h}\"\n#endif\n")
  endif()
endforeach()
string(APPEND tsr_umbrella "int main(void) { printf(\"test_public_headers: tessera %s, every public header on its own and through tessera.h\\n\", TESSERA_VERSION_STRING); return 0; }\n")
file(CONFIGURE OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/public_headers_main.c" CONTENT "${tsr_umbrella}")
add_executable(test_public_headers ${CMAKE_CURRENT_BINARY_DIR}/public_headers_main.c ${tsr_header_sources})
target_include_directories(test_public_headers PRIVATE ${PROJECT_SOURCE_DIR}/include)
add_test(NAME test_public_headers COMMAND test_public_headers)
