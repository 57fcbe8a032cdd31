# SPDX-License-Identifier: GPL-3.0-or-later
# cmake -P script: embed one OpenCL source (or shared header) into a C file.
#   -DINPUT=<file> -DOUTPUT=<file.c> -DSYMBOL=<c identifier> -DNAME=<name used in #line>
# The text is stored as a byte array (not a string literal) so that nothing in the
# source needs escaping, and a "#line 1" directive is prepended so that build logs
# report the line numbers of the real file in kernels/.
file(READ "${INPUT}" hex HEX)
string(LENGTH "${hex}" hexlen)
set(prefix "#line 1 \"${NAME}\"\n")
string(HEX "${prefix}" prefixhex)
set(hex "${prefixhex}${hex}")
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," bytes "${hex}")
string(REGEX REPLACE "(0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,)" "\\1\n" bytes "${bytes}")
file(WRITE "${OUTPUT}.tmp"
  "/* generated from ${NAME} by cmake/embed_kernel.cmake; do not edit */\n"
  "#include <stddef.h>\n"
  "const char ${SYMBOL}[] = {\n${bytes}0x00};\n"
  "const size_t ${SYMBOL}_len = sizeof(${SYMBOL}) - 1;\n")
file(RENAME "${OUTPUT}.tmp" "${OUTPUT}")
