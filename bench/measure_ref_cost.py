#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""The reference cost C_ref of the hierarchy stage in triangle units, measured on what
`tessera analyze` writes (docs/hierarchy.md): the bytes one instance reference costs (X3D: a
<Transform ...><Shape USE='..'/></Transform> line; glTF: one node object of the JSON chunk with
its transform and mesh reference) against the bytes one stored triangle costs (X3D: the
<Shape DEF> of a stored mesh — indices and coordinates — divided by its triangles; glTF: the
binary chunk's index and position bytes of the meshes divided by their triangles).
usage: measure_ref_cost.py OUTDIR (holding scene.x3d and scene.glb)"""
import json
import re
import struct
import sys


def x3d(path):
    text = open(path, encoding="utf-8").read()
    refs = re.findall(r"<Transform[^>]*>\s*<Shape USE='[^']*'\s*/>\s*</Transform>\n?", text)
    ref_bytes = sum(len(r.encode()) for r in refs) / max(len(refs), 1)
    shape_bytes, triangles = 0, 0
    for m in re.finditer(r"<Shape DEF='[^']*'>.*?</Shape>", text, re.S):
        s = m.group(0)
        idx = re.search(r"index='([^']*)'", s)
        if not idx:
            continue
        triangles += len(idx.group(1).split()) // 3
        shape_bytes += len(s.encode())
    return len(refs), ref_bytes, triangles, shape_bytes / max(triangles, 1)


def glb(path):
    data = open(path, "rb").read()
    n = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20:20 + n])
    nodes = [x for x in doc.get("nodes", []) if "mesh" in x]
    node_bytes = sum(len(json.dumps(x, separators=(",", ":"))) + 1 for x in nodes) / max(len(nodes), 1)
    triangles, bytes_ = 0, 0
    acc, views = doc["accessors"], doc["bufferViews"]
    size = {"SCALAR": 1, "VEC3": 3}
    comp = {5121: 1, 5123: 2, 5125: 4, 5126: 4}
    for mesh in doc["meshes"]:
        for prim in mesh["primitives"]:
            ia, pa = acc[prim["indices"]], acc[prim["attributes"]["POSITION"]]
            triangles += ia["count"] // 3
            bytes_ += ia["count"] * comp[ia["componentType"]] + pa["count"] * 3 * comp[pa["componentType"]]
    return len(nodes), node_bytes, triangles, bytes_ / max(triangles, 1)


def main():
    d = sys.argv[1]
    for name, f in (("x3d", x3d), ("glb", glb)):
        n_ref, ref_b, tris, tri_b = f(f"{d}/scene.{name}")
        print(f"{name}: {n_ref} references, {ref_b:.1f} bytes each; {tris} stored triangles, {tri_b:.1f} bytes each; "
              f"C_ref = {ref_b / tri_b:.2f} triangles")


if __name__ == "__main__":
    main()
