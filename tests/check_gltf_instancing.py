#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Checks `tessera analyze` on an instanced glTF against the file's own instancing (used by
tests/test_gltf_instancing.sh). Everything about the input is read here from the glTF itself
(JSON + buffer), independently of tessera and of the generator's truth file:
  * the file's own stored triangles: each mesh referenced by a node counted once (triangle
    primitives: indices / 3, or POSITION count / 3); the flattened triangles: once per reference;
  * each instance's world matrix, composed here in double from the nodes' matrix or TRS, and
    the area-weighted centroid of its mesh in world space.
Asserted on report.json: lossless.ok; the input triangles equal the flattened count; stored
triangles <= the file's own; with --exact (a generated file: one tile per instance, meshes
pairwise non-congruent), every tile's centroid is an instance's, and the classes partition the
tiles exactly as the glTF meshes do (one class per mesh, all its instances in it).
usage: check_gltf_instancing.py INPUT.gltf|glb OUTDIR [--exact] [--truth TRUTH.json]"""
import base64
import json
import math
import struct
import sys


def fail(msg):
    print("check_gltf_instancing: FAIL: " + msg)
    sys.exit(1)


def load_gltf(path):
    data = open(path, "rb").read()
    if data[:4] == b"glTF":
        jlen, = struct.unpack_from("<I", data, 12)
        doc = json.loads(data[20:20 + jlen])
        rest = 20 + jlen
        bin_chunk = None
        if rest + 8 <= len(data):
            blen, btype = struct.unpack_from("<II", data, rest)
            if btype == 0x004E4942:
                bin_chunk = data[rest + 8:rest + 8 + blen]
        buffers = []
        for b in doc.get("buffers", []):
            buffers.append(bin_chunk if "uri" not in b else None)
    else:
        doc = json.loads(data)
        buffers = []
        for b in doc.get("buffers", []):
            uri = b.get("uri", "")
            if uri.startswith("data:"):
                buffers.append(base64.b64decode(uri.split(",", 1)[1]))
            else:
                import os
                buffers.append(open(os.path.join(os.path.dirname(path), uri), "rb").read())
    return doc, buffers


def accessor(doc, buffers, i):
    a = doc["accessors"][i]
    v = doc["bufferViews"][a["bufferView"]]
    buf = buffers[v["buffer"]]
    ncomp = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}[a["type"]]
    fmt = {5126: "f", 5125: "I", 5123: "H", 5121: "B"}[a["componentType"]]
    size = struct.calcsize("<" + fmt)
    stride = v.get("byteStride", size * ncomp)
    base = v.get("byteOffset", 0) + a.get("byteOffset", 0)
    return [struct.unpack_from("<" + fmt * ncomp, buf, base + k * stride) for k in range(a["count"])]


def node_matrix(n):  # column-major 4x4 as a row-major nested list
    if "matrix" in n:
        m = n["matrix"]
        return [[m[4 * c + r] for c in range(4)] for r in range(4)]
    t = n.get("translation", [0, 0, 0]); q = n.get("rotation", [0, 0, 0, 1]); s = n.get("scale", [1, 1, 1])
    x, y, z, w = q
    R = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    return [[R[r][c] * s[c] for c in range(3)] + [t[r]] for r in range(3)] + [[0, 0, 0, 1]]


def mul(A, B):
    return [[sum(A[r][k] * B[k][c] for k in range(4)) for c in range(4)] for r in range(4)]


def main():
    args = sys.argv[1:]
    if len(args) < 2:
        fail(__doc__)
    src, outdir = args[0], args[1]
    exact = "--exact" in args
    truth = json.load(open(args[args.index("--truth") + 1])) if "--truth" in args else None
    doc, buffers = load_gltf(src)
    # instances: walk the default scene's node trees
    roots = doc["scenes"][doc.get("scene", 0)]["nodes"] if doc.get("scenes") else []
    instances = []  # (mesh index, world matrix)
    stack = [(r, [[float(i == j) for j in range(4)] for i in range(4)]) for r in reversed(roots)]
    while stack:
        k, parent = stack.pop()
        n = doc["nodes"][k]
        W = mul(parent, node_matrix(n))
        if "mesh" in n:
            instances.append((n["mesh"], W))
        for c in reversed(n.get("children", [])):
            stack.append((c, W))
    tri = {}
    for mi in sorted({m for m, _ in instances}):
        count = 0
        for p in doc["meshes"][mi]["primitives"]:
            if p.get("mode", 4) != 4:
                continue
            count += (doc["accessors"][p["indices"]]["count"] if "indices" in p else doc["accessors"][p["attributes"]["POSITION"]]["count"]) // 3
        tri[mi] = count
    own_stored = sum(tri.values())
    flat = sum(tri[m] for m, _ in instances)
    r = json.load(open(outdir + "/report.json"))
    f = r["figures"]
    print("check_gltf_instancing: %s: %d meshes used by %d instances, own stored triangles %d, flattened %d; tessera: %d classes, "
          "%d stored meshes, %d stored triangles, tolerance %.3g" % (src, len(tri), len(instances), own_stored, flat, f["classes"],
                                                                     f["stored_meshes"], f["stored_triangles"], r["options"]["tolerance"]))
    if not r["lossless"]["ok"]:
        fail("lossless check not ok")
    if f["input_triangles"] != flat:
        fail("tessera read %d triangles, the file flattens to %d" % (f["input_triangles"], flat))
    if f["stored_triangles"] > own_stored:
        fail("tessera stores %d triangles, more than the file's own instancing (%d)" % (f["stored_triangles"], own_stored))
    if truth is not None and truth["counts"]["stored_triangles"] != own_stored:
        fail("truth says %d stored triangles, the glTF %d" % (truth["counts"]["stored_triangles"], own_stored))
    if not exact:
        return
    # world centroid of every instance (area-weighted over its triangles)
    cents = {}
    for mi in tri:
        sa, sc = 0.0, [0.0, 0.0, 0.0]
        for p in doc["meshes"][mi]["primitives"]:
            pos = accessor(doc, buffers, p["attributes"]["POSITION"])
            idx = [i[0] for i in accessor(doc, buffers, p["indices"])] if "indices" in p else list(range(len(pos)))
            for t in range(0, len(idx) - 2, 3):
                a, b, c = pos[idx[t]], pos[idx[t + 1]], pos[idx[t + 2]]
                u = [b[d] - a[d] for d in range(3)]; v = [c[d] - a[d] for d in range(3)]
                n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
                ar = 0.5 * math.sqrt(sum(x * x for x in n))
                sa += ar
                for d in range(3):
                    sc[d] += ar * (a[d] + b[d] + c[d]) / 3
        cents[mi] = [x / sa for x in sc]
    inst_c = []
    for mi, W in instances:
        c = cents[mi]
        inst_c.append((mi, [sum(W[rr][k] * c[k] for k in range(3)) + W[rr][3] for rr in range(3)]))
    tiles = r["tiles"]
    if len(tiles) != len(instances):
        fail("%d tiles for %d instances" % (len(tiles), len(instances)))
    mesh_of_class = {}
    class_of_mesh = {}
    for t in tiles:
        g = t["centroid"]
        best = min(range(len(inst_c)), key=lambda i: sum((inst_c[i][1][d] - g[d]) ** 2 for d in range(3)))
        d = math.sqrt(sum((inst_c[best][1][k] - g[k]) ** 2 for k in range(3)))
        if d > 1e-3:
            fail("tile %d centroid is %.3g from every instance's" % (t["id"], d))
        mi = inst_c[best][0]
        if mesh_of_class.setdefault(t["class"], mi) != mi:
            fail("class %d holds instances of meshes %d and %d" % (t["class"], mesh_of_class[t["class"]], mi))
        if class_of_mesh.setdefault(mi, t["class"]) != t["class"]:
            fail("mesh %d split over classes %d and %d" % (mi, class_of_mesh[mi], t["class"]))
    if f["classes"] != len(tri) or f["stored_meshes"] != len(tri) or f["stored_triangles"] != own_stored:
        fail("%d classes / %d stored meshes / %d stored triangles, the file has %d meshes (%d triangles)" % (
            f["classes"], f["stored_meshes"], f["stored_triangles"], len(tri), own_stored))


main()
