#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Expands X3D (XML encoding) and glTF binary scenes into world triangles, independently of
tessera, and matches them one to one against the input OBJ (tests/test_x3d_client.sh).

X3D: any node may carry DEF and be USEd later (Shape, Group, Appearance, Coordinate, ...);
Transform composes translation T, center C, rotation R, scaleOrientation SR and scale S in the
order of ISO/IEC 19775-1 §10.4.4: P' = T C R SR S SR^-1 C^-1 P; grouping nodes (Group,
Transform, Collision, StaticGroup, Anchor, Billboard treated as Group) recurse; Shape geometry is
an IndexedTriangleSet or IndexedFaceSet (coordIndex with -1 separators, fanned), `ccw='false'`
reverses the winding. glTF: the node tree from the default scene, TRS or matrix per node,
EXT_mesh_gpu_instancing (TRANSLATION, ROTATION, SCALE per instance, applied before the node's
own transform). Winding: a negative determinant of the composed map flips it (the glTF rule).
Each drawn shape records its colour (X3D Material diffuseColor, glTF baseColorFactor).

usage:
  check_x3d_client.py match INPUT.obj TOL FILE...        every FILE reproduces the input's triangles
  check_x3d_client.py colours INPUT.obj TOL A B          every input triangle gets the same colour in A and B
  check_x3d_client.py grey INPUT.obj TOL FILE...         every drawn shape is plain grey (0.7)
  check_x3d_client.py count FILE                         prints drawn shapes, triangles and mirrored shapes
TOL is absolute (per coordinate); exit 1 on the first failure."""
import json
import re
import math
import os
import struct
import sys
import xml.etree.ElementTree as ET

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import check_analyze as ca  # noqa: E402  (read_obj, Matcher, det3)


def fail(msg):
    print("check_x3d_client: FAIL: " + msg)
    sys.exit(1)


def floats(s):
    return [float(x) for x in s.replace(",", " ").split()]


def mat4_mul(A, B):
    return [[sum(A[r][k] * B[k][c] for k in range(4)) for c in range(4)] for r in range(4)]


def mat4(M3=None, t=(0, 0, 0)):
    M3 = M3 or [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    return [[M3[0][0], M3[0][1], M3[0][2], t[0]], [M3[1][0], M3[1][1], M3[1][2], t[1]], [M3[2][0], M3[2][1], M3[2][2], t[2]],
            [0, 0, 0, 1]]


def det4(A):
    return ca.det3([row[:3] for row in A[:3]])


def apply4(A, p):
    return tuple(A[r][0] * p[0] + A[r][1] * p[1] + A[r][2] * p[2] + A[r][3] for r in range(3))


def inverse_rigid_part(A):
    """Inverse of T·R (R orthogonal) or of a scale: only used on rotations and translations."""
    R = [[A[c][r] for c in range(3)] for r in range(3)]
    t = [-(R[r][0] * A[0][3] + R[r][1] * A[1][3] + R[r][2] * A[2][3]) for r in range(3)]
    return mat4(R, t)


def x3d_shapes(path, marks=None):
    """[(world triangles, colour)] of every drawn Shape of an X3D XML file. marks (a list, or
    None): gets, for each drawn Shape, the visit number of the innermost Group DEF/USE'd as
    'M<i>' around it (tessera's stored mesh written as a symmetry part), or None."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        fail("%s: not well-formed XML: %s" % (path, e))
    scene = root.find("Scene")
    if scene is None:
        fail(path + ": no Scene element")
    defs, out = {}, []

    def resolve(el):
        if el.get("USE"):
            if el.get("USE") not in defs:
                fail("%s: USE='%s' before (or without) its DEF" % (path, el.get("USE")))
            return defs[el.get("USE")]
        if el.get("DEF"):
            defs[el.get("DEF")] = el
        return el

    def register(el):  # DEFs inside a subtree are registered on first traversal of it
        return resolve(el)

    def colour_of(shape):
        app = shape.find("Appearance")
        if app is None:
            return None
        app = register(app)
        mat = app.find("Material")
        if mat is None:
            return None
        mat = register(mat)
        return tuple(floats(mat.get("diffuseColor", "0.8 0.8 0.8")))

    def geometry(shape):
        for g in shape:
            if g.tag in ("IndexedTriangleSet", "IndexedFaceSet"):
                g = register(g)
                coord = g.find("Coordinate")
                if coord is None:
                    fail(path + ": geometry without Coordinate")
                coord = register(coord)
                pts = floats(coord.get("point", ""))
                P = [tuple(pts[3 * i:3 * i + 3]) for i in range(len(pts) // 3)]
                tris = []
                if g.tag == "IndexedTriangleSet":
                    idx = [int(x) for x in g.get("index", "").split()]
                    if len(idx) % 3:
                        fail(path + ": index count not a multiple of 3")
                    tris = [(idx[i], idx[i + 1], idx[i + 2]) for i in range(0, len(idx), 3)]
                else:
                    face = []
                    for x in [int(v) for v in g.get("coordIndex", "").replace(",", " ").split()] + [-1]:
                        if x >= 0:
                            face.append(x)
                            continue
                        tris += [(face[0], face[k], face[k + 1]) for k in range(1, len(face) - 1)]
                        face = []
                if any(i < 0 or i >= len(P) for t in tris for i in t):
                    fail(path + ": index out of range")
                ccw = g.get("ccw", "true").lower() != "false"
                return [(P[a], P[b], P[c]) if ccw else (P[a], P[c], P[b]) for a, b, c in tris]
        fail(path + ": Shape without IndexedTriangleSet or IndexedFaceSet")

    def transform(el):
        T = floats(el.get("translation", "0 0 0"))
        C = floats(el.get("center", "0 0 0"))
        R = ca.axis_angle(*floats(el.get("rotation", "0 0 1 0")))
        SR = ca.axis_angle(*floats(el.get("scaleOrientation", "0 0 1 0")))
        S = floats(el.get("scale", "1 1 1"))
        m = mat4(None, T)
        m = mat4_mul(m, mat4(None, C))
        m = mat4_mul(m, mat4(R))
        m = mat4_mul(m, mat4(SR))
        m = mat4_mul(m, mat4([[S[0], 0, 0], [0, S[1], 0], [0, 0, S[2]]]))
        m = mat4_mul(m, inverse_rigid_part(mat4(SR)))
        m = mat4_mul(m, mat4(None, [-c for c in C]))
        return m

    visits = [0]

    def walk(el, A, depth, mark=None):
        if depth > 200:
            fail(path + ": nesting deeper than 200 (a USE cycle?)")
        for ch in el:
            node = resolve(ch)
            if node.tag == "Shape":
                tris = geometry(node)
                flip = det4(A) < 0
                w = []
                for t in tris:
                    q = [apply4(A, p) for p in t]
                    w.append((q[0], q[2], q[1]) if flip else tuple(q))
                out.append((w, colour_of(node), flip))
                if marks is not None:
                    marks.append(mark)
            elif node.tag == "Transform":
                walk(node, mat4_mul(A, transform(node)), depth + 1, mark)
            elif node.tag == "Group" and re.fullmatch(r"M\d+", ch.get("DEF") or ch.get("USE") or ""):
                visits[0] += 1
                walk(node, A, depth + 1, visits[0])
            elif node.tag in ("Group", "Collision", "StaticGroup", "Anchor", "Billboard", "Switch"):
                if node.tag == "Switch":
                    choice = int(node.get("whichChoice", "-1"))
                    kids = [k for k in node]
                    if 0 <= choice < len(kids):
                        sub = ET.Element("Group")
                        sub.append(kids[choice])
                        walk(sub, A, depth + 1, mark)
                    continue
                walk(node, A, depth + 1, mark)
            # other nodes (Viewpoint, NavigationInfo, WorldInfo, ...) draw nothing

    walk(scene, mat4(), 0)
    return out


def glb_shapes(path, marks=None):
    """[(world triangles, colour)] of every drawn mesh primitive (per instance) of a GLB. marks
    (a list, or None): gets, for each, (the visit number of its node's parent, its mesh)."""
    data = open(path, "rb").read()
    magic, version, length = struct.unpack_from("<4sII", data, 0)
    if magic != b"glTF" or version != 2 or length != len(data):
        fail(path + ": not a GLB 2.0 container of the stated length")
    jlen, _ = struct.unpack_from("<II", data, 12)
    gltf = json.loads(data[20:20 + jlen])
    blen, _ = struct.unpack_from("<II", data, 20 + jlen)
    binary = data[28 + jlen:28 + jlen + blen]

    def accessor(i):
        a = gltf["accessors"][i]
        bv = gltf["bufferViews"][a["bufferView"]]
        off = bv.get("byteOffset", 0) + a.get("byteOffset", 0)
        ncomp = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[a["type"]]
        fmt = {5126: "f", 5125: "I", 5123: "H", 5121: "B"}[a["componentType"]]
        size = struct.calcsize("<" + fmt) * ncomp
        stride = bv.get("byteStride", size)
        vals = []
        for k in range(a["count"]):
            v = struct.unpack_from("<%d%s" % (ncomp, fmt), binary, off + k * stride)
            vals.append(v if ncomp > 1 else v[0])
        return vals

    def quat(x, y, z, w):
        return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]

    def trs(t, r, s):
        R = quat(*r)
        return mat4([[R[i][j] * s[j] for j in range(3)] for i in range(3)], t)

    def local(node):
        if "matrix" in node:
            m = node["matrix"]
            return [[m[0], m[4], m[8], m[12]], [m[1], m[5], m[9], m[13]], [m[2], m[6], m[10], m[14]], [0, 0, 0, 1]]
        return trs(node.get("translation", [0, 0, 0]), node.get("rotation", [0, 0, 0, 1]), node.get("scale", [1, 1, 1]))

    materials = gltf.get("materials", [])
    mesh_prims = []
    for mesh in gltf["meshes"]:
        prims = []
        for prim in mesh["primitives"]:
            if prim.get("mode", 4) != 4:
                fail(path + ": primitive mode is not TRIANGLES")
            P = accessor(prim["attributes"]["POSITION"])
            idx = accessor(prim["indices"])
            col = None
            if "material" in prim:
                col = tuple(materials[prim["material"]].get("pbrMetallicRoughness", {}).get("baseColorFactor", [1, 1, 1, 1])[:3])
            prims.append(([(P[idx[i]], P[idx[i + 1]], P[idx[i + 2]]) for i in range(0, len(idx), 3)], col))
        mesh_prims.append(prims)
    out = []

    def draw(mesh, A, parent=None):
        flip = det4(A) < 0
        for tris, col in mesh_prims[mesh]:
            w = []
            for t in tris:
                q = [apply4(A, p) for p in t]
                w.append((q[0], q[2], q[1]) if flip else tuple(q))
            out.append((w, col, flip))
            if marks is not None:
                marks.append((parent, mesh))

    visits = [0]

    def walk(ni, A, depth, parent=None):
        if depth > 200:
            fail(path + ": node tree deeper than 200 (a cycle?)")
        node = gltf["nodes"][ni]
        visits[0] += 1
        me = visits[0]
        B = mat4_mul(A, local(node))
        if "mesh" in node:
            ext = node.get("extensions", {}).get("EXT_mesh_gpu_instancing")
            if ext:
                if "EXT_mesh_gpu_instancing" not in gltf.get("extensionsUsed", []):
                    fail(path + ": EXT_mesh_gpu_instancing used but not declared")
                at = ext["attributes"]
                n = gltf["accessors"][next(iter(at.values()))]["count"]
                T = accessor(at["TRANSLATION"]) if "TRANSLATION" in at else [(0, 0, 0)] * n
                Rq = accessor(at["ROTATION"]) if "ROTATION" in at else [(0, 0, 0, 1)] * n
                S = accessor(at["SCALE"]) if "SCALE" in at else [(1, 1, 1)] * n
                for k in range(n):
                    draw(node["mesh"], mat4_mul(B, trs(T[k], Rq[k], S[k])))
            else:
                draw(node["mesh"], B, parent)
        for c in node.get("children", []):
            walk(c, B, depth + 1, me)

    for ni in gltf["scenes"][gltf.get("scene", 0)]["nodes"]:
        walk(ni, mat4(), 0)
    return out


def shapes(path):
    return glb_shapes(path) if path.endswith(".glb") else x3d_shapes(path)


def match_faces(label, drawn, source, tol):
    """One-to-one oriented match; returns the input face index of every drawn triangle."""
    n_in = sum(len(f) - 2 for f in source)
    n = sum(len(w) for w, _, _ in drawn)
    if n != n_in:
        fail("%s: %d triangles, the input has %d" % (label, n, n_in))
    m = ca.Matcher(source, tol)
    faces = []
    for w, col, _ in drawn:
        for t in w:
            if not m.take(t, True):
                fail("%s: a triangle %r matches no input triangle within %.3g" % (label, t, tol))
            faces.append((m.last, col))
    if m.missing():
        fail("%s: %d input triangles missing" % (label, m.missing()))
    return faces


def main():
    if len(sys.argv) < 3:
        fail(__doc__)
    cmd = sys.argv[1]
    if cmd == "count":
        d = shapes(sys.argv[2])
        print("%d %d %d" % (len(d), sum(len(w) for w, _, _ in d), sum(1 for _, _, f in d if f)))
        return
    source, tol, files = ca.read_obj(sys.argv[2]), float(sys.argv[3]), sys.argv[4:]
    if cmd == "match":
        for f in files:
            d = shapes(f)
            match_faces(f, d, source, tol)
            print("check_x3d_client: %s: %d shapes, %d triangles, %d mirrored: the input's triangles within %.3g" %
                  (f, len(d), sum(len(w) for w, _, _ in d), sum(1 for _, _, fl in d if fl), tol))
    elif cmd == "colours":
        a, b = (dict(match_faces(f, shapes(f), source, tol)) for f in files[:2])
        cols = set()
        for i, ca_ in a.items():
            cb = b.get(i)
            if ca_ is None or cb is None or max(abs(x - y) for x, y in zip(ca_, cb)) > 2e-3:
                fail("input face %d: colour %r in %s, %r in %s" % (i, ca_, files[0], cb, files[1]))
            cols.add(tuple(round(x, 3) for x in ca_))
        print("check_x3d_client: %s and %s agree on the colour of every triangle (%d colours)" % (files[0], files[1], len(cols)))
    elif cmd == "grey":
        for f in files:
            for w, col, _ in shapes(f):
                if col is None or max(abs(x - 0.7) for x in col) > 1e-3:
                    fail("%s: a shape of colour %r, expected grey 0.7" % (f, col))
        print("check_x3d_client: %s: plain grey" % " ".join(files))
    else:
        fail("unknown command " + cmd)


if __name__ == "__main__":
    main()
