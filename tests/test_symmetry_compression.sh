#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# analyze --symmetry-compression auto|off (thesis §5.1, host/instancing/symmetry_parts.c), run by
# ctest on generated scenes (fresh seed each run, printed; TESSERA_TEST_SEED replays). Every
# output is matched triangle for triangle against the input by tests/check_analyze.py, which
# expands the files itself (Group DEF/USE of the parts, glTF child nodes): symmetry parts must
# stay lossless. Scenes:
#  1. the solids catalogue (tessera-gen catalogue: Platonic and Archimedean solids, prisms,
#     antiprisms, pyramids, tubes, geodesic and UV spheres, 6 digits) as one scene: auto stores
#     fewer triangles than off, most solids are written as parts, the 40-gon tube (640 triangles,
#     D40h) at most 160; off writes no part;
#  2. a mirror-only (Cs) part, a random bumpy shell symmetric about one plane with a symmetric
#     triangulation: written as half its triangles (and those the plane cuts) under Cs;
#  3. the generated furniture scene (boxes and 40-gon tube legs, 6 digits, a hierarchy of
#     groups): lossless, stored triangles at most 0.6 x those of off in the preset pose and
#     fewer than off's in this run's random pose;
#  4. surface mode on the catalogue: re-meshed fundamental regions (thesis §5.2), the surface
#     check of check_analyze.py, the 40-gon tube (rounded, random pose) at most mesh mode's cost;
# and the Khronos validator and tovrmlx3d read the outputs of 1, 2 and 4 cleanly.
set -euo pipefail
: "${TESSERA_BIN:?}" "${TESSERA_GEN_BIN:?}" "${TESSERA_SOURCE_DIR:?}"
seed="${TESSERA_TEST_SEED:-$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')}"
echo "test_symmetry_compression: seed $seed (TESSERA_TEST_SEED=$seed replays)"
fail() { echo "test_symmetry_compression: FAIL: $*"; echo "test_symmetry_compression: seed $seed"; exit 1; }
trap 'echo "test_symmetry_compression: FAILED at line $LINENO (seed $seed)"' ERR
w="$PWD/symmetry_compression_work"
rm -rf "$w" && mkdir -p "$w"
check="python3 $TESSERA_SOURCE_DIR/tests/check_analyze.py"
fig() { python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["figures"][sys.argv[2]])' "$1/report.json" "$2"; }
skipped=""

# ---- 1. the catalogue, one scene
"$TESSERA_GEN_BIN" catalogue "$w/cat" --seed "$seed" >/dev/null
python3 - "$w/cat" "$w/catalogue.obj" <<'EOF'
import os, sys
out, n = [], 0
for name in sorted(os.listdir(sys.argv[1])):
    V, F = [], []
    for line in open(os.path.join(sys.argv[1], name)):
        p = line.split()
        if p and p[0] == "v":
            V.append(line)
        elif p and p[0] == "f":
            F.append([int(x.split("/")[0]) for x in p[1:]])
    out += V + ["f " + " ".join(str(i + n) for i in f) + "\n" for f in F]
    n += len(V)
open(sys.argv[2], "w").write("".join(out))
EOF
"$TESSERA_BIN" analyze "$w/catalogue.obj" -o "$w/cat_auto" --quiet 2>"$w/stderr" || fail "catalogue, auto: $(cat "$w/stderr")"
[ ! -s "$w/stderr" ] || fail "catalogue, auto: stderr: $(cat "$w/stderr")"
"$TESSERA_BIN" analyze "$w/catalogue.obj" -o "$w/cat_off" --quiet --symmetry-compression off
$check "$w/cat_auto" "$w/catalogue.obj" || fail "catalogue, auto: the output is not the input"
$check "$w/cat_off" "$w/catalogue.obj" || fail "catalogue, off: the output is not the input"
python3 - "$w/cat_auto/report.json" "$w/cat_off/report.json" "$w/cat_auto/scene.x3d" "$w/cat_off/scene.x3d" <<'EOF' || fail "catalogue"
import json, re, sys
a, o = (json.load(open(p)) for p in sys.argv[1:3])
fa, fo = a["figures"], o["figures"]
if a["options"]["symmetry_compression"] != "auto" or o["options"]["symmetry_compression"] != "off":
    sys.exit("options.symmetry_compression %r / %r" % (a["options"]["symmetry_compression"], o["options"]["symmetry_compression"]))
if fo["symmetry_compressed_meshes"] or fo["stored_triangles"] != fo["stored_triangles_without_symmetry"]:
    sys.exit("off: %d meshes as parts, %d of %d triangles" % (fo["symmetry_compressed_meshes"], fo["stored_triangles"],
                                                               fo["stored_triangles_without_symmetry"]))
if re.search(r"<Group DEF='M\d+'", open(sys.argv[4]).read()):
    sys.exit("off: scene.x3d holds a part group")
if fa["stored_triangles_without_symmetry"] != fo["stored_triangles"]:
    sys.exit("auto and off disagree on the meshes: %d / %d" % (fa["stored_triangles_without_symmetry"], fo["stored_triangles"]))
if not 2 * fa["symmetry_compressed_meshes"] > fa["stored_meshes"] or not 3 * fa["stored_triangles"] < fo["stored_triangles"]:
    sys.exit("auto: %d of %d meshes as parts, %d stored triangles against %d" %
             (fa["symmetry_compressed_meshes"], fa["stored_meshes"], fa["stored_triangles"], fo["stored_triangles"]))
if not fa["x3d"]["instanced_bytes"] < fo["x3d"]["instanced_bytes"]:
    sys.exit("auto's scene.x3d is not smaller: %d / %d bytes" % (fa["x3d"]["instanced_bytes"], fo["x3d"]["instanced_bytes"]))
if len(re.findall(r"<Group DEF='M\d+'", open(sys.argv[3]).read())) != fa["symmetry_compressed_meshes"]:
    sys.exit("auto: scene.x3d's part groups are not the compressed meshes")
tubes = [m for m in a["meshes"] if a["tiles"][m["tile"]]["group"] == "D40h" and "symmetry_part" in m]
if not tubes or min(m["symmetry_part"]["stored_triangles"] for m in tubes) > 160:
    sys.exit("the 40-gon tube (D40h): %r" % [m.get("symmetry_part") for m in a["meshes"]
                                                             if a["tiles"][m["tile"]]["group"] == "D40h"])
print("test_symmetry_compression: catalogue: %d meshes, %d as parts; stored %d -> %d triangles; X3D %d -> %d bytes, "
      "GLB %d -> %d; the 40-gon tube %d of %d under %s" %
      (fa["stored_meshes"], fa["symmetry_compressed_meshes"], fo["stored_triangles"], fa["stored_triangles"],
       fo["x3d"]["instanced_bytes"], fa["x3d"]["instanced_bytes"], fo["glb"]["instanced_bytes"], fa["glb"]["instanced_bytes"],
       tubes[0]["symmetry_part"]["stored_triangles"], tubes[0]["triangles"], tubes[0]["symmetry_part"]["group"]))
EOF

# ---- 2. a mirror-only part
python3 - "$w/cs.obj" "$seed" <<'EOF'
import math, random, sys
rng = random.Random(int(sys.argv[2]))
# a bumpy half shell over x in [0, 1] (columns 0..nx), mirrored to x < 0; the column x = 0 is
# shared, and every cell is split by the diagonal that the mirror maps onto the mirrored cell's
nx, ny = 6, 9
h = {(i, j): 0.3 * rng.random() for i in range(nx + 1) for j in range(ny + 1)}
V, index = [], {}
def vert(i, j):
    key = (i, j)
    if key not in index:
        x = i / nx
        index[key] = len(V) + 1
        V.append((x, j / ny * 1.7, 0.4 + h[(abs(i), j)] + 0.2 * math.cos(2.1 * x)))
    return index[key]
F = []
for i in range(-nx, nx):
    for j in range(ny):
        a, b, c, d = vert(i, j), vert(i + 1, j), vert(i + 1, j + 1), vert(i, j + 1)
        if i >= 0:
            F += [(a, b, c), (a, c, d)]
        else:  # the mirror image of cell (-i-1, j)'s split: diagonal from (i+1, j) to (i, j+1)
            F += [(a, b, d), (b, c, d)]
open(sys.argv[1], "w").write("".join("v %.6f %.6f %.6f\n" % p for p in V) + "".join("f %d %d %d\n" % f for f in F))
EOF
"$TESSERA_BIN" analyze "$w/cs.obj" -o "$w/cs" --quiet --ref-cost 1
$check "$w/cs" "$w/cs.obj" || fail "Cs part: the output is not the input"
python3 - "$w/cs/report.json" <<'EOF' || fail "Cs part"
import json, sys
r = json.load(open(sys.argv[1]))
m = r["meshes"]
if len(m) != 1 or "symmetry_part" not in m[0]:
    sys.exit("the mirror-symmetric shell is not written as a part: %r" % [x.get("symmetry_part") for x in m])
sp = m[0]["symmetry_part"]
if sp["group"] != "Cs" or sp["order"] != 2 or 2 * len(sp["part"]) + len(sp["fixed"]) != m[0]["triangles"] or \
        not 2 * sp["stored_triangles"] <= m[0]["triangles"] + len(sp["fixed"]):
    sys.exit("Cs part: %r of %d triangles" % ({k: v for k, v in sp.items() if k not in ("part", "fixed")}, m[0]["triangles"]))
print("test_symmetry_compression: Cs shell: %d triangles stored as %d (%d fixed) under %s, %d piece(s)" %
      (m[0]["triangles"], sp["stored_triangles"], len(sp["fixed"]), sp["group"], sp["pieces"]))
EOF

# ---- 4. surface mode (thesis §5.2): the catalogue re-meshed to fundamental regions
# --match surface may use every element of a tile's group, its triangulation aside: the stored
# triangles fall below those of --symmetry-compression off, some meshes are re-meshed regions,
# the 40-gon tube (640 triangles, rounded) costs at most what mesh mode's part costs, and check_analyze's own two-sided
# surface check (orientation included) passes on both files.
"$TESSERA_BIN" analyze "$w/catalogue.obj" -o "$w/cat_surf" --quiet --match surface 2>"$w/stderr" ||
  fail "catalogue, surface: $(cat "$w/stderr")"
"$TESSERA_BIN" analyze "$w/catalogue.obj" -o "$w/cat_surf_off" --quiet --match surface --symmetry-compression off
$check "$w/cat_surf" "$w/catalogue.obj" || fail "catalogue, surface, auto: the output is not the input's surface"
"$TESSERA_BIN" analyze "$w/cat/tube40.obj" -o "$w/tube_surf" --quiet --match surface
"$TESSERA_BIN" analyze "$w/cat/tube40.obj" -o "$w/tube_mesh" --quiet
$check "$w/tube_surf" "$w/cat/tube40.obj" || fail "tube40, surface: the output is not the input's surface"
python3 - "$w/cat_surf/report.json" "$w/cat_surf_off/report.json" "$w/tube_surf/report.json" "$w/tube_mesh/report.json" <<'EOF' || fail "catalogue, surface"
import json, sys
a, o, t, tm = (json.load(open(p)) for p in sys.argv[1:5])
fa, fo = a["figures"], o["figures"]
if not fa["stored_triangles"] < fo["stored_triangles"]:
    sys.exit("surface: auto stores %d triangles, off %d" % (fa["stored_triangles"], fo["stored_triangles"]))
remeshed = [m for m in a["meshes"] if m.get("symmetry_part", {}).get("remeshed")]
if not remeshed:
    sys.exit("surface: no mesh re-meshed to a fundamental region")
if a["surface"]["ok"] is not True or t["surface"]["ok"] is not True or a["surface"]["flat_tiles"]:
    sys.exit("surface: the check failed, or wrote tiles flat")
tube = t["figures"]["stored_triangles"]
# the exact generator tube stores 40 (bench/RESULTS.md); this one is rounded to 6 digits in a
# random pose, and its region holds 32-42 on most seeds (every chamber-aligned region under C4v
# or C5v of this tube is at most 48), but the subgroup search does not always find a chamber
# whose walls run along vertex lines (49 at seed 3342211200, 72 under a smaller group at seed
# 2143423250); it picks by cost (stored triangles + C_ref (|K| - 1)), so that cost is never
# above the mesh-mode part's
def cost(r):
    m = r["meshes"][0]
    p = m.get("symmetry_part")
    return (p["stored_triangles"] + 6 * (p["order"] - 1)) if p else m["triangles"]
if cost(t) > cost(tm):
    sys.exit("the 40-gon tube: surface mode's cost %d above mesh mode's %d (%d stored triangles)" % (cost(t), cost(tm), tube))
print("test_symmetry_compression: surface: catalogue stored %d -> %d triangles, %d meshes re-meshed (%d parts written whole "
      "again by the check); X3D %d -> %d bytes; tube40: %d of 640 (%s)" % (fo["stored_triangles"],
      fa["stored_triangles"], len(remeshed), fa["symmetry_parts_dropped"],
      fo["x3d"]["instanced_bytes"], fa["x3d"]["instanced_bytes"], tube,
      [m["symmetry_part"]["group"] for m in t["meshes"] if "symmetry_part" in m]))
EOF

# ---- readers: the Khronos validator and tovrmlx3d
if [ -f "${TESSERA_NODE_MODULES:-}/gltf-validator/package.json" ] && command -v node >/dev/null; then
  NODE_PATH="$TESSERA_NODE_MODULES" node "$TESSERA_SOURCE_DIR/tests/gltf_validate.js" "$w/cat_auto/scene.glb" "$w/cs/scene.glb" "$w/cat_surf/scene.glb" \
    || fail "the glTF validator reports errors"
elif [ "${TESSERA_REQUIRE_GLTF_VALIDATOR:-0}" = 1 ]; then
  fail "gltf-validator is not installed in ${TESSERA_NODE_MODULES:-?}"
else
  skipped="$skipped the glTF validator;"
fi
if command -v tovrmlx3d >/dev/null; then
  for d in cat_auto cs cat_surf; do
    tovrmlx3d "$w/$d/scene.x3d" --encoding xml >"$w/$d.rt.x3d" 2>"$w/$d.tovrml" || fail "tovrmlx3d $d: $(head -3 "$w/$d.tovrml")"
    [ ! -s "$w/$d.tovrml" ] || fail "tovrmlx3d $d warns: $(head -3 "$w/$d.tovrml")"
  done
else
  skipped="$skipped tovrmlx3d;"
fi

# ---- 3. the furniture scene: the preset pose (the scene of the 0.6 x target) and this run's
# random pose. On about 1 pose in 10 a corner drawn from the legs' part (orbit mean plus the
# instance's and the arcs' error) misses a tile's floor tolerance by a few per cent, and the check
# writes the legs whole again (401 stored, seed 3565921300): lossless, less compressed. So the
# random pose is held to the lossless check and to storing less than off; the preset to 0.6 x.
for pose in preset "$seed"; do
  if [ "$pose" = preset ]; then gs=(); else gs=(--seed "$pose"); fi
  "$TESSERA_GEN_BIN" scene "$w/furniture.ply" --hierarchy --furniture "${gs[@]}" --obj --quiet
  "$TESSERA_BIN" analyze "$w/furniture.obj" -o "$w/f_auto" --quiet 2>"$w/stderr" || fail "furniture $pose, auto: $(cat "$w/stderr")"
  [ ! -s "$w/stderr" ] || fail "furniture $pose, auto: stderr: $(cat "$w/stderr")"
  "$TESSERA_BIN" analyze "$w/furniture.obj" -o "$w/f_off" --quiet --symmetry-compression off
  $check "$w/f_auto" "$w/furniture.obj" || fail "furniture $pose, auto: the output is not the input"
  auto=$(fig "$w/f_auto" stored_triangles) off=$(fig "$w/f_off" stored_triangles)
  echo "test_symmetry_compression: furniture ($pose): stored $off -> $auto triangles ($(fig "$w/f_auto" symmetry_compressed_meshes) meshes as parts, $(fig "$w/f_auto" symmetry_parts_dropped) written whole again by the check)"
  if [ "$pose" = preset ]; then
    [ $((10 * auto)) -le $((6 * off)) ] || fail "furniture: $auto stored triangles with auto, more than 0.6 x $off"
  else
    [ "$auto" -lt "$off" ] || fail "furniture $pose: $auto stored triangles with auto, not fewer than off's $off"
  fi
  [ "$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["lossless"]["ok"])' "$w/f_auto/report.json")" = True ] ||
    fail "furniture $pose, auto: the check failed"
done
rm -rf "$w"
if [ -n "$skipped" ]; then
  echo "test_symmetry_compression: the other checks passed, but skipped:$skipped (seed $seed)"
  exit 77
fi
echo "test_symmetry_compression: ok"
