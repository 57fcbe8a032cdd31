#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""The stages' layer order, checked on the sources.

The order is CMakeLists.txt's TESSERA_HOST_STAGES (lowest first), then cli on top. CMake gives
each stage the include paths of its own and the lower stages' folders only, so an upward
include of an internal header fails to build; the public headers (include/tessera) share one
include path, so this script checks them:

  - every folder of host/ is a stage of the list (or cli), and every stage a folder;
  - every public header belongs to one stage (PUBLIC_STAGE below; a new header must be added);
  - a public header includes only public headers of its own or lower stages;
  - a host source includes only public headers of its own or lower stages, and internal headers
    of its own or lower folders (what CMake also enforces, checked here with a clearer message).

Usage: check_layers.py [SOURCE_DIR]. Exit 0 when the order holds, 1 with one line per breach.
"""
import os
import re
import sys

PUBLIC_STAGE = {
    "status.h": "common",
    "device.h": "cl",
    "meanshift.h": "solvers", "independent_set.h": "solvers",
    "soup.h": "loaders",
    "tiles.h": "tiles",
    "moments.h": "moments", "sh.h": "moments", "classes.h": "moments",
    "symmetry.h": "symmetry", "distance.h": "symmetry",
    "isometry.h": "instancing", "symmetry_parts.h": "instancing", "instancing.h": "instancing",
    "surface_check.h": "instancing", "constructive.h": "instancing",
    "scene.h": "local",
    "patterns.h": "patterns",
    "hierarchy.h": "hierarchy",
    "export.h": "writers", "hierarchy_io.h": "writers", "report_html.h": "writers",
    "analyze.h": "pipeline", "verdict.h": "pipeline", "tessera.h": "pipeline",
}
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..")
    cm = open(os.path.join(root, "CMakeLists.txt")).read()
    m = re.search(r"set\(TESSERA_HOST_STAGES([^)]*)\)", cm)
    if not m:
        print("check_layers: CMakeLists.txt has no TESSERA_HOST_STAGES")
        return 1
    stages = m.group(1).split() + ["cli"]
    rank = {s: i for i, s in enumerate(stages)}
    bad = []
    host = os.path.join(root, "host")
    folders = sorted(d for d in os.listdir(host) if os.path.isdir(os.path.join(host, d)))
    for d in folders:
        if d not in rank:
            bad.append("host/%s/ is no stage of TESSERA_HOST_STAGES" % d)
    for s in stages:
        if s not in folders:
            bad.append("stage %s has no folder host/%s/" % (s, s))
    internal = {}  # header name -> folder
    for d in folders:
        for f in os.listdir(os.path.join(host, d)):
            if f.endswith(".h"):
                if f in internal:
                    bad.append("internal header %s in both host/%s and host/%s" % (f, internal[f], d))
                internal[f] = d
    pub = os.path.join(root, "include", "tessera")
    for h in sorted(os.listdir(pub)):
        if not h.endswith(".h"):
            continue
        if h not in PUBLIC_STAGE:
            bad.append("include/tessera/%s belongs to no stage (add it to tests/check_layers.py)" % h)
            continue
        for inc in INCLUDE.findall(open(os.path.join(pub, h)).read()):
            name = inc[len("tessera/"):] if inc.startswith("tessera/") else None
            if name is None:
                bad.append("include/tessera/%s includes a non-public header \"%s\"" % (h, inc))
            elif name in PUBLIC_STAGE and rank[PUBLIC_STAGE[name]] > rank[PUBLIC_STAGE[h]]:
                bad.append("include/tessera/%s (%s) includes tessera/%s of the higher stage %s"
                           % (h, PUBLIC_STAGE[h], name, PUBLIC_STAGE[name]))
    for d in folders:
        if d not in rank:
            continue
        for f in sorted(os.listdir(os.path.join(host, d))):
            if not f.endswith((".c", ".h")):
                continue
            for inc in INCLUDE.findall(open(os.path.join(host, d, f)).read()):
                if inc.startswith("tessera/"):
                    name = inc[len("tessera/"):]
                    owner = PUBLIC_STAGE.get(name)
                else:
                    owner = internal.get(os.path.basename(inc))
                if owner is None:
                    continue  # a kernel header or a generated file
                if rank[owner] > rank[d]:
                    bad.append("host/%s/%s includes \"%s\" of the higher stage %s" % (d, f, inc, owner))
    for b in bad:
        print("check_layers:", b)
    print("check_layers: %d stages (%s), %d breach(es)" % (len(stages), " < ".join(stages), len(bad)))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
