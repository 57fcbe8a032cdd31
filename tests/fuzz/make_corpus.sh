#!/bin/sh
# SPDX-License-Identifier: GPL-3.0-or-later
# Writes a tiny seed corpus for fuzz_load: one small valid file of each native format
# (and a few variants), so the fuzzer starts from inputs that get past the headers.
# Usage: tests/fuzz/make_corpus.sh DIR
set -eu
dir=${1:?usage: make_corpus.sh DIR}
mkdir -p "$dir"

printf '# cube corner\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\no top\nf 1 2 3 4\ng side a\nf 1/1 2/1 5/1\nf -1//1 -2//1 -3//1\nf 1/1/1 3/1/1 5/1/1\nl 1 2\np 3\ns off\nusemtl m\n' > "$dir/quad.obj"
printf 'v 0 0 0 1\nv 2 0 0 0.5 0.5 0.5\nv 2 1 0\nv 1 0.5 0 \\\n\nv 0 1 0\nf 1 2 3 4 5\n' > "$dir/concave.obj"

printf 'ply\nformat ascii 1.0\ncomment tiny\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n4 0 1 2 3\n' > "$dir/ascii.ply"
# binary little endian: 3 float vertices, one triangle (uchar count, int indices)
{
  printf 'ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n'
  printf '\000\000\000\000\000\000\000\000\000\000\000\000'
  printf '\000\000\200\077\000\000\000\000\000\000\000\000'
  printf '\000\000\000\000\000\000\200\077\000\000\000\000'
  printf '\003\000\000\000\000\001\000\000\000\002\000\000\000'
} > "$dir/binary_le.ply"
# binary big endian with double x y z, an extra uchar property and an extra element
{
  printf 'ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty uchar flag\nproperty double x\nproperty double y\nproperty double z\nelement face 1\nproperty list int uint vertex_indices\nelement extra 1\nproperty list uchar short data\nend_header\n'
  printf '\001\000\000\000\000\000\000\000\000\000\000\000\000\000\000\000\000\000\000\000\000\000\000\000\000'
  printf '\001\077\360\000\000\000\000\000\000\000\000\000\000\000\000\000\000\000\000\000\000\000\000\000\000'
  printf '\001\000\000\000\000\000\000\000\000\077\360\000\000\000\000\000\000\000\000\000\000\000\000\000\000'
  printf '\000\000\000\003\000\000\000\000\000\000\000\001\000\000\000\002'
  printf '\002\000\001\000\002'
} > "$dir/binary_be.ply"

printf 'solid tiny\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n   vertex 0 1 0\n  endloop\n endfacet\nendsolid tiny\nsolid second\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 1\n   vertex 1 0 1\n   vertex 0 1 1\n  endloop\n endfacet\nendsolid second\n' > "$dir/ascii.stl"
# binary STL: 80-byte header starting with "solid", count 1, one 50-byte record
{
  printf 'solid binary header'
  head -c 61 /dev/zero
  printf '\001\000\000\000'
  head -c 12 /dev/zero
  printf '\000\000\000\000\000\000\000\000\000\000\000\000'
  printf '\000\000\200\077\000\000\000\000\000\000\000\000'
  printf '\000\000\000\000\000\000\200\077\000\000\000\000'
  printf '\000\000'
} > "$dir/binary.stl"

printf 'OFF\n# square and triangle\n5 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 2 0\n4 0 1 2 3 255 0 0\n3 3 2 4\n' > "$dir/square.off"
printf '4OFF 3 1 0\n0 0 0 1\n2 0 0 2\n0 3 0 3\n3 0 1 2\n' > "$dir/homogeneous.off"
printf 'COFF\n3 1 3\n0 0 0 1 0 0 1\n1 0 0 0 1 0 1\n0 1 0 0 0 1 1\n3 0 1 2\n' > "$dir/colour.off"
echo "corpus written to $dir ($(ls "$dir" | wc -l) files)"
