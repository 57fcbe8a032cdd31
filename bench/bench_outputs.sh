#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Bytes of the hierarchical, one-level (--hierarchy none) and flat outputs of `tessera analyze`,
# side by side (bench/RESULTS.md, the section on the outputs). Run in a directory holding a.obj, h3.obj, g2.obj, g3.obj
# (the tessera-gen commands are in RESULTS.md); TESSERA_BIN overrides the binary.
set -euo pipefail
T="${TESSERA_BIN:-$(dirname "$0")/../build/tessera}"
row() { # name dir_hier dir_none dir_gpu
  python3 - "$@" <<'PY'
import json, os, sys
n, h, o, g = sys.argv[1:5]
r = json.load(open(h + "/report.json")); hf = r["hierarchy"]
sz = lambda d, f: os.path.getsize(os.path.join(d, f)) if d != "-" else 0
print("| %s | %d | %d | %d / %d | %d | %d | %d | %d | %d | %.3f |" % (n, r["input"]["triangles"], r["figures"]["tiles"], hf["depth"], hf["nodes"],
      sz(h, "scene.x3d"), sz(o, "scene.x3d"), sz(h, "flat.x3d"), sz(h, "scene.glb"), sz(o, "scene.glb"), hf["compression"]))
if g != "-": print("  gpu-instancing scene.glb of %s: %d bytes" % (n, sz(g, "scene.glb")))
PY
}
for n in a h3 g2 g3; do
  $T analyze $n.obj -o c_$n --quiet; $T analyze $n.obj -o c_${n}_none --quiet --hierarchy none; $T analyze $n.obj -o c_${n}_gpu --quiet --gpu-instancing
  row $n c_$n c_${n}_none c_${n}_gpu
done
C="${TESSERA_CONFERENCE:-conference.obj}"
$T analyze $C -o c_conf --quiet; $T analyze $C -o c_conf_none --quiet --hierarchy none
row conference c_conf c_conf_none -
