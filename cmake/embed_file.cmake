# SPDX-License-Identifier: GPL-3.0-or-later
# cmake -P script: embed one file's bytes into a C file, as `const char SYMBOL[]` (NUL-terminated)
# and `const size_t SYMBOL_len` (without the NUL). Used for the scripts of report.html
# (three.min.js and host/writers/report_view.js; see the "report.html" block of CMakeLists.txt).
#   -DINPUT=<file or empty> -DOUTPUT=<file.c> -DSYMBOL=<c identifier>
# An empty INPUT writes an empty text (length 0): report.html is then written without what the
# file would have provided.
if(INPUT)
  file(READ "${INPUT}" hex HEX)
else()
  set(hex "")
endif()
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," bytes "${hex}")
string(REGEX REPLACE "(0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,)" "\\1\n" bytes "${bytes}")
file(WRITE "${OUTPUT}.tmp"
  "/* generated from ${INPUT} by cmake/embed_file.cmake; do not edit */\n"
  "#include <stddef.h>\n"
  "const char ${SYMBOL}[] = {\n${bytes}0x00};\n"
  "const size_t ${SYMBOL}_len = sizeof(${SYMBOL}) - 1;\n")
file(RENAME "${OUTPUT}.tmp" "${OUTPUT}")
