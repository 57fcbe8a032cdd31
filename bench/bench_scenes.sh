#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Scene-level benchmarks (not tests), figures for bench/RESULTS.md, printed as Markdown tables:
#  1. load + tiles on generated soups of 1e5, 1e6, 1e7 and 12.7e6 triangles (binary PLY,
#     unindexed: every triangle its own three vertices, so welding does real work), triangles/s
#     per stage, peak memory against the size of the triangles in double precision (72 B each);
#  2. the native loaders against Assimp on the same 1e6-triangle scene as PLY, OBJ and STL;
#  3. load + tiles on the real scenes and models of ../shared/data;
#  4. `tessera analyze` on the shared scenes and generated scenes of 1e5, 1e6, 1e7 triangles,
#     side by side with the peers a user would try on the same soup: assimp export -fi
#     (aiProcess_FindInstances), gltfpack (lossless -noq, and its default quantized output), and
#     glTF-Transform dedup + instance when installed in build-bench-node/ (npm);
#  5. scaling of `tessera analyze` on the soups of part 1's generator (--soup --shapes 16) at
#     1e6, 3e6, 6e6 and 12.7e6 triangles: every stage's time and the exponent of its least-squares
#     fit t = c n^k (log t against log n); with TESSERA_BENCH_BASELINE=/path/to/old/tessera the
#     old binary runs on the same soups and every output file is compared (report.json without
#     its timing and peak-memory fields).
# Usage: bash bench/bench_scenes.sh [BUILD_DIR] [WORK_DIR]     (defaults: build, /tmp/tessera-bench)
#   TESSERA_BENCH_SIZES="100000 1000000" limits part 1 and 4; TESSERA_BENCH_SKIP_PEERS=1;
#   TESSERA_BENCH_PARTS="1 3" runs only those parts (default 1 2 3 4); part 5 sizes:
#   TESSERA_BENCH_SCALING_SIZES (default "1000000 3000000 6000000 12700000"; the 12.7e6 soup is a
#   1.1 GB PLY: give a WORK_DIR outside the repository).
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
build="${1:-build}"
work="${2:-/tmp/tessera-bench}"
bin="$build/tessera"
gen="$build/bench/gen/tessera-gen"
shared="${TESSERA_SHARED_DATA:-../shared/data}"
sizes="${TESSERA_BENCH_SIZES:-100000 1000000 10000000 12700000}"
parts=" ${TESSERA_BENCH_PARTS:-1 2 3 4} "
part() { [[ "$parts" == *" $1 "* ]]; }
mkdir -p "$work"
echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores, $(free -g | awk '/Mem:/{print $2}') GiB; $(date -u +%Y-%m-%d)"
echo "tessera: $("$bin" devices 2>/dev/null | tail -1)"
echo

py_tiles_row() { # py_tiles_row JSON WALL LABEL
  python3 - "$@" <<'EOF'
import json, sys
r = json.load(open(sys.argv[1])); wall = float(sys.argv[2]); label = sys.argv[3]
n = r["input"]["triangles"]; t = r["timing_s"]
def rate(s): return "%.1f M/s" % (n / s / 1e6) if s > 0 else "-"
mem = r.get("peak_memory_bytes", 0)
print("| %s | %d | %d | %.3f (%s) | %.3f (%s) | %.3f (%s) | %.3f (%s) | **%.2f** | %.2f GB | %.2fx |" % (
    label, n, r["tile_count"], t["load"], rate(t["load"]), t["weld"], rate(t["weld"]), t["connect"], rate(t["connect"]),
    t["measure"], rate(t["measure"]), wall, mem / 1e9, mem / (72.0 * n)))
EOF
}

timed() { # timed OUTVAR cmd...: wall seconds of the command
  local s e
  s=$(date +%s.%N)
  "${@:2}" >/dev/null 2>"$work/stderr" || { echo "FAILED: ${*:2}: $(head -2 "$work/stderr")" >&2; printf -v "$1" '%s' "-1"; return 1; }
  e=$(date +%s.%N)
  printf -v "$1" '%.3f' "$(echo "$e - $s" | bc)"
}

if part 1; then # (parts are not indented: their heredocs must start in column 1)
echo "## 1. Load + tiles, generated soups (binary PLY, unindexed)"
echo
echo "| input | triangles | tiles | load s (rate) | weld s (rate) | connect s (rate) | measure s (rate) | wall s (disk to tiles, whole process) | peak RSS | peak / (72 B x triangles) |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
for n in $sizes; do
  f="$work/soup_$n.ply"
  [ -s "$f" ] || "$gen" scene "$f" --triangles "$n" --soup --shapes 16 --quiet
  sync
  timed wall "$bin" tiles "$f" --json "$work/tiles_$n.json" --quiet && py_tiles_row "$work/tiles_$n.json" "$wall" "soup $n"
done
echo

fi

if part 2; then
echo "## 2. Native loaders vs Assimp, the same 1e6-triangle scene"
echo
echo "| format | file MB | native load s | Assimp load s | Assimp / native | triangles (native = Assimp) |"
echo "|---|---:|---:|---:|---:|---|"
base="$work/loaders"
[ -s "$base.ply" ] || "$gen" scene "$base.ply" --triangles 1000000 --obj --stl --quiet
for ext in ply obj stl; do
  f="$base.$ext"
  "$bin" tiles "$f" --json "$work/ln.json" --loader native --quiet 2>/dev/null
  "$bin" tiles "$f" --json "$work/la.json" --loader assimp --quiet 2>/dev/null
  python3 - "$f" "$work/ln.json" "$work/la.json" "$ext" <<'EOF'
import json, os, sys
n = json.load(open(sys.argv[2])); a = json.load(open(sys.argv[3]))
tn, ta = n["timing_s"]["load"], a["timing_s"]["load"]
same = n["input"]["triangles"] == a["input"]["triangles"]
print("| %s | %.0f | %.3f | %.3f | %.1fx | %d %s |" % (sys.argv[4], os.path.getsize(sys.argv[1]) / 1e6, tn, ta, ta / tn,
      n["input"]["triangles"], "equal" if same else "DIFFER (%d)" % a["input"]["triangles"]))
EOF
done
echo

fi

if part 3 && [ -d "$shared" ]; then
  echo "## 3. Load + tiles, ../shared/data"
  echo
  echo "| input | triangles | tiles | load s (rate) | weld s (rate) | connect s (rate) | measure s (rate) | wall s | peak RSS | peak / (72 B x triangles) |"
  echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
  for f in "$shared"/scenes/*.xz "$shared"/models/*.xz; do
    name="$(basename "$f" .xz)"
    [ -s "$work/$name" ] || xz -dc "$f" >"$work/$name"
    timed wall "$bin" tiles "$work/$name" --json "$work/tiles_$name.json" --quiet && py_tiles_row "$work/tiles_$name.json" "$wall" "$name"
  done
  echo
fi

analyze_row() { # analyze_row INPUT LABEL
  local in="$1" label="$2" out="$work/an_$2"
  timed wall /usr/bin/time -f "%M" -o "$work/rss" "$bin" analyze "$in" -o "$out" --quiet || return
  python3 - "$out/report.json" "$wall" "$label" "$(cat "$work/rss")" <<'EOF'
import json, sys
r = json.load(open(sys.argv[1])); f = r["figures"]; t = r["timing_s"]; wall = float(sys.argv[2]); rss = int(sys.argv[4]) * 1024
stages = "load %.2f, tiles %.2f, moments %.2f, classes %.2f, groups %.2f, isometries %.2f, export %.2f, check %.2f" % (
    t["load"], t["tiles"], t["moments"], t["classes"], t["symmetry_groups"], t["isometries"], t["export"], t["lossless_check"])
print("| %s | %d | %d | %d | %d | %d | %d | %.3f | %.2f | %.2f | %.3g | **%.2f** | %s | %.2f GB |" % (
    sys.argv[3], f["input_triangles"], f["tiles"], f["classes"], f["stored_meshes"], f["instances"], f["mirrored_instances"],
    f["triangle_compression"], f["x3d"]["ratio"], f["glb"]["ratio"], r["lossless"]["max_deviation_glb"], wall, stages, rss / 1e9))
EOF
}

peers_row() { # peers_row INPUT.obj LABEL FLAT_GLB
  local in="$1" label="$2" flat="$3" w
  local gt="build-bench-node/node_modules/.bin/gltf-transform"
  timed w assimp export "$in" "$work/p_assimp.glb" -fglb2 -fi && a_s=$w || a_s=-1
  timed w gltfpack -i "$in" -o "$work/p_gltfpack_noq.glb" -noq && g_s=$w || g_s=-1
  timed w gltfpack -i "$in" -o "$work/p_gltfpack.glb" && gq_s=$w || gq_s=-1
  t_s=-1
  if [ -x "$gt" ]; then
    timed w bash -c "'$gt' dedup '$flat' '$work/p_dd.glb' && '$gt' instance '$work/p_dd.glb' '$work/p_gt.glb'" && t_s=$w
  fi
  python3 - "$label" "$flat" "$a_s" "$work/p_assimp.glb" "$g_s" "$work/p_gltfpack_noq.glb" "$gq_s" "$work/p_gltfpack.glb" "$t_s" "$work/p_gt.glb" <<'EOF'
import json, os, struct, sys
def glb(path):
    d = open(path, "rb").read()
    jl = struct.unpack_from("<I", d, 12)[0]
    g = json.loads(d[20:20 + jl])
    meshes = g.get("meshes", [])
    prims = sum(len(m["primitives"]) for m in meshes)
    nodes = [n for n in g.get("nodes", []) if "mesh" in n]
    inst = sum(1 for n in g.get("nodes", []) if "extensions" in n and "EXT_mesh_gpu_instancing" in n["extensions"])
    tris = 0
    for m in meshes:
        for p in m["primitives"]:
            tris += g["accessors"][p["indices"]]["count"] // 3 if "indices" in p else g["accessors"][p["attributes"]["POSITION"]]["count"] // 3
    return len(meshes), len(nodes), tris, os.path.getsize(path), inst
label, flat = sys.argv[1], sys.argv[2]
flat_bytes = os.path.getsize(flat)
for name, k in (("assimp export -fi", 3), ("gltfpack -noq (lossless)", 5), ("gltfpack (default: quantized, lossy)", 7), ("glTF-Transform dedup+instance (on flat.glb)", 9)):
    s = float(sys.argv[k])
    if s < 0 or not os.path.exists(sys.argv[k + 1]):
        print("| %s | %s | not run |  |  |  |  |" % (label, name)); continue
    m, n, t, b, inst = glb(sys.argv[k + 1])
    print("| %s | %s | %d meshes | %d mesh nodes%s | %d stored triangles | %.2f (vs tessera flat.glb) | %.2f s |" % (
        label, name, m, n, " (%d GPU-instanced)" % inst if inst else "", t, flat_bytes / b, s))
EOF
}

if part 5; then
echo "## 5. tessera analyze scaling, generated soups (--soup --shapes 16)"
echo
scaling_sizes="${TESSERA_BENCH_SCALING_SIZES:-1000000 3000000 6000000 12700000}"
baseline="${TESSERA_BENCH_BASELINE:-}"
runs=()
for n in $scaling_sizes; do
  f="$work/soup_$n.ply"
  [ -s "$f" ] || "$gen" scene "$f" --triangles "$n" --soup --shapes 16 --quiet
  load=$(cut -d' ' -f1 /proc/loadavg) # the machine is shared: the load next to every figure
  timed wall "$bin" analyze "$f" -o "$work/scale_$n" --quiet || continue
  runs+=("$n:$wall:$load:$work/scale_$n/report.json")
  if [ -n "$baseline" ]; then
    load=$(cut -d' ' -f1 /proc/loadavg)
    timed wall_old "$baseline" analyze "$f" -o "$work/scale_old_$n" --quiet || continue
    runs+=("old$n:$wall_old:$load:$work/scale_old_$n/report.json")
    same=1
    for o in scene.x3d scene.glb flat.x3d flat.glb; do cmp -s "$work/scale_$n/$o" "$work/scale_old_$n/$o" || { same=0; echo "outputs differ at $n: $o"; }; done
    python3 - "$work/scale_$n/report.json" "$work/scale_old_$n/report.json" <<'EOF2' || same=0
import json, sys
def strip(p):
    r = json.load(open(p)); r.pop("timing_s", None); r.pop("peak_memory_bytes", None)
    if isinstance(r.get("hierarchy"), dict): r["hierarchy"].pop("time_s", None)  # the stage's own clock
    return r
a, b = strip(sys.argv[1]), strip(sys.argv[2])
for k in sorted(set(a) | set(b)):
    if a.get(k) != b.get(k): print("report.json differs in", k)
sys.exit(0 if a == b else 1)
EOF2
    [ "$same" = 1 ] && echo "outputs at $n: identical to the baseline's (report.json without timings)" || echo "outputs at $n: DIFFER from the baseline's"
  fi
done
echo
python3 - "${runs[@]}" <<'EOF2'
import json, math, sys
stages = ["load", "tiles", "moments", "classes", "symmetry_groups", "isometries", "variants", "local_symmetries", "patterns",
          "hierarchy", "export", "lossless_check"]
rows = {"new": [], "old": []}
for spec in sys.argv[1:]:
    label, wall, load, path = spec.split(":", 3)
    r = json.load(open(path)); t = r["timing_s"]
    which = "old" if label.startswith("old") else "new"
    rows[which].append((r["input"]["triangles"], float(wall), [t.get(s, 0.0) for s in stages], r.get("peak_memory_bytes", 0), float(load)))
def fit(xs, ys):
    pts = [(math.log(x), math.log(y)) for x, y in zip(xs, ys) if y > 0]
    if len(pts) < 2: return float("nan")
    mx = sum(p[0] for p in pts) / len(pts); my = sum(p[1] for p in pts) / len(pts)
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    return sum((p[0] - mx) * (p[1] - my) for p in pts) / sxx if sxx > 0 else float("nan")
for which in ("new", "old"):
    rs = rows[which]
    if not rs: continue
    print("%s binary:" % ("this" if which == "new" else "baseline"))
    print()
    print("| triangles | load (1 min, at the start) | " + " | ".join(stages) + " | wall s | peak RSS |")
    print("|---:|---:|" + "---:|" * (len(stages) + 2))
    for n, wall, ts, mem, load in rs:
        print("| %d | %.2f | " % (n, load) + " | ".join("%.2f" % x for x in ts) + " | **%.1f** | %.2f GB |" % (wall, mem / 1e9))
    ns = [r[0] for r in rs]
    print("| exponent k (t ~ n^k) | | " + " | ".join("%.2f" % fit(ns, [r[2][i] for r in rs]) for i in range(len(stages))) +
          " | %.2f | |" % fit(ns, [r[1] for r in rs]))
    print()
EOF2
fi

part 4 || exit 0
echo "## 4. tessera analyze"
echo
echo "| input | triangles | tiles | classes | stored meshes | instances | mirrored | triangle compression | X3D ratio | GLB ratio | max deviation (GLB) | wall s | stages s | peak RSS |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|"
inputs=()
if [ -d "$shared" ]; then
  for name in conference mori_knob scrub_pine; do
    [ -s "$work/$name.obj" ] && inputs+=("$work/$name.obj:$name")
  done
fi
for n in $sizes; do
  [ "$n" = 12700000 ] && continue
  f="$work/scene_$n.ply" # analyzed as binary PLY; the peers read the same scene as OBJ
  [ -s "$f" ] || "$gen" scene "$f" --triangles "$n" --shapes 24 --obj --quiet
  inputs+=("$f:generated_$n")
done
for spec in "${inputs[@]}"; do
  analyze_row "${spec%%:*}" "${spec#*:}"
done
echo
for spec in "${inputs[@]}"; do
  f="${spec%%:*}" label="${spec#*:}"
  python3 - "$f" "$label" <<'EOF'
import json, os, sys
f, label = sys.argv[1], sys.argv[2]
t = os.path.splitext(f)[0] + ".truth.json"
if os.path.exists(t):
    tr = json.load(open(t))
    used = sorted({c["mesh"] for c in tr["copies"]}); tri = {m["id"]: m["triangles"] for m in tr["meshes"]}
    print("ground truth of %s: %d copies, %d distinct meshes, optimum triangle compression %.3f" % (
        label, len(tr["copies"]), len(used), tr["counts"]["triangles"] / sum(tri[i] for i in used)))
EOF
done
echo
if [ "${TESSERA_BENCH_SKIP_PEERS:-0}" != 1 ]; then
  echo "### Peers on the same soups (what each finds)"
  echo
  echo "| input | tool | meshes | nodes | stored triangles | GLB size ratio | time |"
  echo "|---|---|---:|---:|---:|---:|---:|"
  for spec in "${inputs[@]}"; do
    f="${spec%%:*}" label="${spec#*:}"
    f="${f%.*}.obj"
    [ -s "$f" ] || continue
    n=$(python3 -c "import json;print(json.load(open('$work/an_$label/report.json'))['input']['triangles'])" 2>/dev/null || echo 0)
    [ "$n" -gt 2000000 ] && { echo "| $label | (peers skipped above 2e6 triangles) | | | | | |"; continue; }
    peers_row "$f" "$label" "$work/an_$label/flat.glb"
  done
fi
