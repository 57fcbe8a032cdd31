#!/bin/bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The local-symmetries stage, reference vs all-pairs mapping, side by side (bench/RESULTS.md).
# Usage: BASE=old/tessera NEW=build/tessera [ALLPAIRS=0] bench/bench_reference_vs_all_pairs.sh SCENE...
# side by side: base (main 1de8bbb) and new (eqv), reference and all-pairs
NEW="${NEW:-build/tessera}"; BASE="${BASE:-build/tessera}"
run() { # label bin input mapping
  nice -n 19 $2 local-symmetries $3 --json "${TMPDIR:-/tmp}/reference_vs_all_pairs.json" --mapping $4 --quiet || { echo "$1 failed"; return; }
  python3 - "$1" "${TMPDIR:-/tmp}/reference_vs_all_pairs.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[2])); t = d["timing_s"]
stage = sum(t[k] for k in ("graph", "labels", "component_classes", "points", "meanshift", "merge", "join") if k in t)
print("%-28s stage %.3f s (graph %.3f classes %.3f points %.3f meanshift %.3f) total %.2f s, %d local symmetries, %d points, %s classes"
      % (sys.argv[1], stage, t["graph"], t["component_classes"], t["points"], t["meanshift"], t["total"], len(d["local_symmetries"]),
         d["mappings"]["proper_points"] + d["mappings"]["improper_points"], d.get("reference_mapping", {}).get("component_classes", "-")))
PY
}
for f in "$@"; do
  for r in 1 2; do
    run "$(basename $f) base reference" $BASE $f reference
    run "$(basename $f) new reference" $NEW $f reference
    [ "${ALLPAIRS:-1}" = 1 ] && run "$(basename $f) new all-pairs" $NEW $f all-pairs
  done
done
