#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Independent check of a `tessera analyze` output directory (used by tests/test_analyze.sh).

It re-reads the written files rather than trusting report.json:
  * report.json: valid against docs/schema/report.schema.json; lossless.ok, deviations within the tolerance, every triangle rebuilt
    (check = lossless), or surface.ok and distances within the tolerance (check = surface, `analyze --match surface`);
  * scene.x3d / flat.x3d: well-formed XML; one DEF per stored mesh, one USE per other tile,
    mirrored Transforms (negative determinant) counted; both files expanded into world
    triangles and matched one to one against the input OBJ within the tolerance;
  * scene.glb / flat.glb: GLB container, one glTF mesh per stored mesh, one node per tile,
    negative-determinant node matrices counted, expanded and matched against the input with
    the glTF winding rule (a node with a negative determinant flips the winding);
  * check = surface (every class one stored mesh, re-meshed copies instances of it): instead of
    the one-to-one match of scene.x3d / scene.glb, an own surface distance (closest points on
    triangles, a uniform grid; nothing of tessera's): every vertex of every expanded instance
    lies within the distance the report claims of the input's surface and every input vertex
    within it of the expanded instances' surface (two-sided, d_A of eq. 4.8), triangle centroids
    both ways within the tolerance, every instance triangle facing like an input triangle
    under it, each instance's area and centroid those of its tile, the total area the input's;
    the flat files are still matched one to one;
  * with a generator truth file: stored meshes and stored triangles equal the optimum of
    tile-level instancing (one per distinct mesh used by some copy), or with check = surface
    one stored mesh per congruence class of the truth (a base shape with its re-meshed and
    mirrored copies; each near miss its own).
usage: check_analyze.py OUTDIR INPUT.obj [TRUTH.json]      exit 1 on the first failure
"""
import json
import math
import os
import re
import struct
import sys
import xml.etree.ElementTree as ET


def fail(msg):
    print("check_analyze: FAIL: " + msg)
    sys.exit(1)


def read_obj(path):
    """The faces of an OBJ as corner lists (polygons kept whole: tessera triangulates them by
    ear clipping, and the check accepts any n-2 triangles on a polygon's corners)."""
    verts, faces = [], []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                verts.append(tuple(float(x) for x in line.split()[1:4]))
            elif line.startswith("f "):
                idx = [int(tok.split("/")[0]) for tok in line.split()[1:]]
                faces.append(tuple(verts[i - 1 if i > 0 else len(verts) + i] for i in idx))
    return faces


def det3(M):
    return (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
            M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]))


def apply(M, t, p):
    return tuple(M[r][0] * p[0] + M[r][1] * p[1] + M[r][2] * p[2] + t[r] for r in range(3))


def axis_angle(ax, ay, az, ang):
    n = math.sqrt(ax * ax + ay * ay + az * az)
    if n == 0:
        return [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    x, y, z = ax / n, ay / n, az / n
    c, s, C = math.cos(ang), math.sin(ang), 1 - math.cos(ang)
    return [[c + x * x * C, x * y * C - z * s, x * z * C + y * s], [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
            [z * x * C - y * s, z * y * C + x * s, c + z * z * C]]


def matmul(A, B):
    return [[sum(A[r][k] * B[k][c] for k in range(3)) for c in range(3)] for r in range(3)]


class Matcher:
    """One-to-one matching of produced triangles against the input faces within tol (largest
    corner distance, per coordinate). A triangle face takes one triangle with the same corners
    (same orientation when `oriented`); a polygon of n corners takes n-2 triangles whose corners
    are distinct corners of it, oriented like its Newell normal when `oriented`."""

    def __init__(self, faces, tol):
        self.tol = tol
        self.cell = max(tol * 4, 1e-300)
        self.grid = {}
        self.faces = faces
        self.left = [len(f) - 2 for f in faces]
        self.normal = [self.newell(f) if len(f) > 3 else None for f in faces]
        self.poly_grid = {}  # polygons by the cells of their corners
        for i, f in enumerate(faces):  # triangles by the cell of their centroid
            if len(f) == 3:
                self.grid.setdefault(self.key(self.centroid(f)), []).append(i)
            else:
                for k in {self.key(p) for p in f}:
                    self.poly_grid.setdefault(k, []).append(i)

    @staticmethod
    def centroid(t):
        return ((t[0][0] + t[1][0] + t[2][0]) / 3, (t[0][1] + t[1][1] + t[2][1]) / 3, (t[0][2] + t[1][2] + t[2][2]) / 3)

    @staticmethod
    def newell(f):
        n = [0.0, 0.0, 0.0]
        for i in range(len(f)):
            a, b = f[i], f[(i + 1) % len(f)]
            n[0] += (a[1] - b[1]) * (a[2] + b[2])
            n[1] += (a[2] - b[2]) * (a[0] + b[0])
            n[2] += (a[0] - b[0]) * (a[1] + b[1])
        return n

    def key(self, c):
        return tuple(int(math.floor(c[r] / self.cell)) for r in range(3))

    def close(self, a, b):
        return max(abs(a[r] - b[r]) for r in range(3)) <= self.tol

    @staticmethod
    def dist(a, b):
        return max(abs(a[r] - b[r]) for r in range(3))

    def same(self, t, u, oriented):
        """Largest corner distance of the best corner correspondence, or None."""
        rots = [(0, 1, 2), (1, 2, 0), (2, 0, 1)]
        if not oriented:
            rots += [(0, 2, 1), (2, 1, 0), (1, 0, 2)]
        best = None
        for p in rots:
            d = max(self.dist(t[i], u[p[i]]) for i in range(3))
            if d <= self.tol and (best is None or d < best):
                best = d
        return best

    def on_polygon(self, t, i, oriented):
        f = self.faces[i]
        used, worst = set(), 0.0
        for p in t:
            k = min((j for j in range(len(f)) if j not in used), key=lambda j: self.dist(p, f[j]))
            if self.dist(p, f[k]) > self.tol:
                return None
            worst = max(worst, self.dist(p, f[k]))
            used.add(k)
        if oriented:
            e1 = [t[1][r] - t[0][r] for r in range(3)]
            e2 = [t[2][r] - t[0][r] for r in range(3)]
            c = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]]
            if sum(c[r] * self.normal[i][r] for r in range(3)) < 0:
                return None
        return worst

    def take(self, t, oriented):
        """Match t to the closest input face with room left (greedy, closest first)."""
        seen, best, best_i = set(), None, -1
        for grid, p in ((self.grid, self.centroid(t)), (self.poly_grid, t[0])):
            if not grid:
                continue
            # a point within tol of p lies in p's cell or, where p is within tol of a cell face
            # (cells are 4 tol wide), in the neighbour across that face
            rng = []
            for r in range(3):
                u = p[r] / self.cell
                c = int(math.floor(u))
                f = u - c
                rng.append((c,) + ((c - 1,) if f < 0.26 else ()) + ((c + 1,) if f > 0.74 else ()))
            for kx in rng[0]:
                for ky in rng[1]:
                    for kz in rng[2]:
                        for i in grid.get((kx, ky, kz), ()):
                            if i in seen or self.left[i] <= 0:
                                continue
                            seen.add(i)
                            d = self.same(t, self.faces[i], oriented) if len(self.faces[i]) == 3 else self.on_polygon(t, i, oriented)
                            if d is not None and (best is None or d < best):
                                best, best_i = d, i
        if best_i < 0:
            return False
        self.left[best_i] -= 1
        self.last = best_i  # the input face taken
        return True

    def missing(self):
        return sum(self.left)


def floats(s):
    return [float(x) for x in s.replace(",", " ").split()]


def x3d_triangles(path):
    """World triangles of a tessera X3D file, DEF/USE and Transforms expanded; also counts."""
    root = ET.parse(path).getroot()
    scene = root.find("Scene")
    if scene is None:
        fail(path + ": no Scene element")
    defs, tris, counts = {}, [], {"DEF": 0, "USE": 0, "plain": 0, "mirrored": 0, "stored_triangles": 0}
    groups = []  # the world triangles of each Shape, in file order (one per tile)

    def shape_tris(shape):
        its = shape.find("IndexedTriangleSet")
        if its is None:
            fail(path + ": Shape without IndexedTriangleSet")
        coord = its.find("Coordinate")
        pts = floats(coord.get("point"))
        idx = [int(x) for x in its.get("index").split()]
        if len(idx) % 3 or len(pts) % 3:
            fail(path + ": index or point count not a multiple of 3")
        P = [tuple(pts[3 * i:3 * i + 3]) for i in range(len(pts) // 3)]
        if any(i < 0 or i >= len(P) for i in idx):
            fail(path + ": index out of range")
        return [(P[idx[i]], P[idx[i + 1]], P[idx[i + 2]]) for i in range(0, len(idx), 3)]

    group_defs = {}
    inside = [0]  # > 0 while inside a stored mesh written as a part (Group DEF/USE 'M<i>')

    def walk(node, M, t):
        for ch in node:
            if ch.tag == "Group" and re.fullmatch(r"M\d+", ch.get("DEF") or ch.get("USE") or ""):
                # a stored mesh written as a part under its symmetries: one mesh-level DEF or USE;
                # the Shapes in it are the part (DEF'd once, USEd under each element) and the fixed
                # triangles, whose stored triangles count at the DEF only
                groups.append([])  # one tile: the part under every element and the fixed triangles
                if ch.get("USE"):
                    counts["USE"] += 1
                    el = group_defs.get(ch.get("USE"))
                    if el is None:
                        fail(path + ": USE of an undefined Group DEF " + ch.get("USE"))
                    inside[0] += 1
                    saved = counts["stored_triangles"]
                    walk(el, M, t)
                    counts["stored_triangles"] = saved
                    inside[0] -= 1
                else:
                    counts["DEF"] += 1
                    group_defs[ch.get("DEF")] = ch
                    inside[0] += 1
                    walk(ch, M, t)
                    inside[0] -= 1
                continue
            if ch.tag == "Transform":
                tr = floats(ch.get("translation", "0 0 0"))
                R = axis_angle(*floats(ch.get("rotation", "0 0 1 0")))
                S = floats(ch.get("scale", "1 1 1"))
                L = [[R[r][c] * S[c] for c in range(3)] for r in range(3)]
                if det3(L) < 0 and not inside[0]:  # a tile's, not an element's inside a part
                    counts["mirrored"] += 1
                walk(ch, matmul(M, L), apply(M, t, tr))
            elif ch.tag == "Shape":
                if ch.get("USE"):
                    counts["USE"] += 0 if inside[0] else 1
                    local = defs.get(ch.get("USE"))
                    if local is None:
                        fail(path + ": USE of an undefined DEF " + ch.get("USE"))
                else:
                    local = shape_tris(ch)
                    if ch.get("DEF"):
                        counts["DEF"] += 0 if inside[0] else 1
                        defs[ch.get("DEF")] = local
                    elif not inside[0]:  # a tile without copies, in world coordinates
                        counts["plain"] += 1
                    counts["stored_triangles"] += len(local)
                flip = det3(M) < 0  # the winding rule of glTF, which viewers also apply to X3D
                if not inside[0]:
                    groups.append([])
                for tri in local:
                    w = [apply(M, t, p) for p in tri]
                    tris.append((w[0], w[2], w[1]) if flip else tuple(w))
                    groups[-1].append(tris[-1])
            else:
                walk(ch, M, t)

    walk(scene, [[1, 0, 0], [0, 1, 0], [0, 0, 1]], (0.0, 0.0, 0.0))
    counts["groups"] = groups
    return tris, counts


def glb_triangles(path):
    """World triangles of a tessera GLB (flat node hierarchy, node matrices), winding per the
    glTF rule; also counts."""
    data = open(path, "rb").read()
    magic, version, length = struct.unpack_from("<4sII", data, 0)
    if magic != b"glTF" or version != 2 or length != len(data):
        fail(path + ": not a GLB 2.0 container of the stated length")
    jlen, jtype = struct.unpack_from("<II", data, 12)
    if jtype != 0x4E4F534A:
        fail(path + ": first chunk is not JSON")
    gltf = json.loads(data[20:20 + jlen])
    blen, btype = struct.unpack_from("<II", data, 20 + jlen)
    if btype != 0x004E4942:
        fail(path + ": second chunk is not BIN")
    binary = data[28 + jlen:28 + jlen + blen]

    def accessor(i):
        a = gltf["accessors"][i]
        bv = gltf["bufferViews"][a["bufferView"]]
        off = bv.get("byteOffset", 0) + a.get("byteOffset", 0)
        ncomp = {"SCALAR": 1, "VEC3": 3}[a["type"]]
        fmt = {5126: "f", 5125: "I", 5123: "H", 5121: "B"}[a["componentType"]]
        vals = struct.unpack_from("<%d%s" % (a["count"] * ncomp, fmt), binary, off)
        return [vals[k:k + ncomp] for k in range(0, len(vals), ncomp)] if ncomp > 1 else list(vals)

    mesh_tris = []
    stored = 0
    for mesh in gltf["meshes"]:
        tl = []
        for prim in mesh["primitives"]:
            if prim.get("mode", 4) != 4:
                fail(path + ": primitive mode is not TRIANGLES")
            P = accessor(prim["attributes"]["POSITION"])
            idx = accessor(prim["indices"])
            tl += [(P[idx[i]], P[idx[i + 1]], P[idx[i + 2]]) for i in range(0, len(idx), 3)]
        mesh_tris.append(tl)
        stored += len(tl)
    tris, mirrored, nodes_with_mesh, groups = [], 0, 0, []

    def local(node):
        if "matrix" in node:  # column major
            m = node["matrix"]
            M = [[m[0], m[4], m[8]], [m[1], m[5], m[9]], [m[2], m[6], m[10]]]
            t = (m[12], m[13], m[14])
        else:  # TRS: M = T R S, rotation a unit quaternion (x, y, z, w)
            x, y, z, w = node.get("rotation", [0, 0, 0, 1])
            if abs(x * x + y * y + z * z + w * w - 1) > 1e-5:
                fail(path + ": rotation quaternion is not unit")
            R = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                 [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                 [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
            S = node.get("scale", [1, 1, 1])
            M = [[R[r][c] * S[c] for c in range(3)] for r in range(3)]
            t = tuple(node.get("translation", [0, 0, 0]))
        return M, t

    # a tile is a root node: one using a mesh, or (a stored mesh written as a part under its
    # symmetries) one whose children draw the part under each element and the fixed triangles
    for root in gltf["scenes"][gltf.get("scene", 0)]["nodes"]:
        node = gltf["nodes"][root]
        if "mesh" not in node and "children" not in node:
            continue  # the camera
        M, t = local(node)
        nodes_with_mesh += 1
        mirrored += det3(M) < 0
        groups.append([])
        stack = [(root, M, t, 0)]
        while stack:
            ni, A, b, depth = stack.pop()
            nd = gltf["nodes"][ni]
            if depth > 1 or (depth and "children" in nd):
                fail(path + ": a node tree deeper than a part's")
            if "mesh" in nd:
                flip = det3(A) < 0
                for tri in mesh_tris[nd["mesh"]]:
                    w = [apply(A, b, p) for p in tri]
                    tris.append((w[0], w[2], w[1]) if flip else tuple(w))
                    groups[-1].append(tris[-1])
            for ci in nd.get("children", []):
                L, u = local(gltf["nodes"][ci])
                stack.append((ci, matmul(A, L), apply(A, b, u), depth + 1))
    return tris, {"meshes": len(gltf["meshes"]), "nodes": nodes_with_mesh, "mirrored": mirrored, "stored_triangles": stored,
                  "groups": groups}


def match(label, produced, source, tol, oriented):
    if len(produced) != sum(len(f) - 2 for f in source):
        fail("%s: %d triangles, the input has %d" % (label, len(produced), sum(len(f) - 2 for f in source)))
    m = Matcher(source, tol)
    for t in produced:
        if not m.take(t, oriented):
            fail("%s: a triangle %r matches no input triangle within %.3g" % (label, t, tol))
    if m.missing():
        fail("%s: %d input triangles missing" % (label, m.missing()))


def sub3(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def dot3(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross3(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def point_triangle_distance(p, a, b, c):
    """Euclidean distance from p to the closed triangle abc: p is projected on the plane when
    the projection falls inside (barycentric signs of the three sub-triangles), otherwise the
    nearest of the three edges (clamped segment projections) wins. Degenerate triangles fall
    to the edge case, which is exact for segments and points."""
    ab, ac = sub3(b, a), sub3(c, a)
    n = cross3(ab, ac)
    nn = dot3(n, n)
    if nn > 1e-24 * dot3(ab, ab) * dot3(ac, ac):
        ap = sub3(p, a)
        h = dot3(ap, n) / nn
        q = (p[0] - h * n[0], p[1] - h * n[1], p[2] - h * n[2])
        if (dot3(cross3(sub3(b, a), sub3(q, a)), n) >= 0 and dot3(cross3(sub3(c, b), sub3(q, b)), n) >= 0 and
                dot3(cross3(sub3(a, c), sub3(q, c)), n) >= 0):
            return abs(h) * math.sqrt(nn)
    best = None
    for u, v in ((a, b), (b, c), (c, a)):
        e = sub3(v, u)
        ee = dot3(e, e)
        s = 0.0 if ee == 0 else min(1.0, max(0.0, dot3(sub3(p, u), e) / ee))
        d = sub3(p, (u[0] + s * e[0], u[1] + s * e[1], u[2] + s * e[2]))
        d = math.sqrt(dot3(d, d))
        best = d if best is None or d < best else best
    return best


def newell(f):
    n = [0.0, 0.0, 0.0]
    for i in range(len(f)):
        a, b = f[i], f[(i + 1) % len(f)]
        n[0] += (a[1] - b[1]) * (a[2] + b[2])
        n[1] += (a[2] - b[2]) * (a[0] + b[0])
        n[2] += (a[0] - b[0]) * (a[1] + b[1])
    return tuple(n)


def point_face_distance(p, f):
    """Distance from p to a face: a triangle, or a polygon taken as the planar region its
    corners bound in the plane of its Newell normal (any shape, convex or not: the projection
    of p inside by the even-odd rule, else the nearest edge). For a non-planar polygon this is
    an approximation within its non-planarity."""
    if len(f) == 3:
        return point_triangle_distance(p, f[0], f[1], f[2])
    n = newell(f)
    nn = math.sqrt(dot3(n, n))
    best = math.inf
    if nn > 0:
        u = (n[0] / nn, n[1] / nn, n[2] / nn)
        c = tuple(sum(q[r] for q in f) / len(f) for r in range(3))
        h = dot3(sub3(p, c), u)
        # 2D coordinates: drop the axis the normal is largest along
        ax = max(range(3), key=lambda r: abs(u[r]))
        i, j = [r for r in range(3) if r != ax]
        x, y = p[i] - h * u[i], p[j] - h * u[j]
        inside = False
        for k in range(len(f)):
            a, b = f[k], f[(k + 1) % len(f)]
            if (a[j] > y) != (b[j] > y) and x < a[i] + (y - a[j]) * (b[i] - a[i]) / (b[j] - a[j]):
                inside = not inside
        if inside:
            best = abs(h)
    for k in range(len(f)):
        a, b = f[k], f[(k + 1) % len(f)]
        e = sub3(b, a)
        ee = dot3(e, e)
        t = 0.0 if ee == 0 else min(1.0, max(0.0, dot3(sub3(p, a), e) / ee))
        d = sub3(p, (a[0] + t * e[0], a[1] + t * e[1], a[2] + t * e[2]))
        best = min(best, math.sqrt(dot3(d, d)))
    return best


class Surface:
    """A set of faces (triangles or polygons) with a uniform grid: each face is listed in every
    cell its bounding box, grown by `reach`, meets, so every face within `reach` of a point is in
    the point's cell. within(p, r <= reach) answers whether some face is within r of p."""

    def __init__(self, tris, reach):
        self.tris = tris
        self.reach = reach
        ext = sorted(max(max(q[r] for q in t) - min(q[r] for q in t) for r in range(3)) for t in tris)
        self.cell = max(ext[len(ext) // 2] if ext else 1.0, 4 * reach, 1e-300)
        self.grid = {}
        self.box = []  # per triangle: lo x, y, z, hi x, y, z (a point farther than r from the box is farther from the triangle)
        for i, t in enumerate(tris):
            self.box.append(tuple(min(q[r] for q in t) for r in range(3)) + tuple(max(q[r] for q in t) for r in range(3)))
            lo = [int(math.floor((self.box[i][r] - reach) / self.cell)) for r in range(3)]
            hi = [int(math.floor((self.box[i][3 + r] + reach) / self.cell)) for r in range(3)]
            for x in range(lo[0], hi[0] + 1):
                for y in range(lo[1], hi[1] + 1):
                    for z in range(lo[2], hi[2] + 1):
                        self.grid.setdefault((x, y, z), []).append(i)

    def near(self, p, r):
        """Indices of the triangles within r (<= reach) of p, and the smallest distance seen."""
        out, best = [], math.inf
        for i in self.grid.get(tuple(int(math.floor(p[k] / self.cell)) for k in range(3)), ()):
            if self.far(i, p, r):
                continue
            d = point_face_distance(p, self.tris[i])
            best = min(best, d)
            if d <= r:
                out.append(i)
        return out, best

    def far(self, i, p, r):
        b = self.box[i]
        return (p[0] < b[0] - r or p[0] > b[3] + r or p[1] < b[1] - r or p[1] > b[4] + r or p[2] < b[2] - r or
                p[2] > b[5] + r)

    def within(self, p, r):
        for i in self.grid.get(tuple(int(math.floor(p[k] / self.cell)) for k in range(3)), ()):
            if self.far(i, p, r):
                continue
            if point_face_distance(p, self.tris[i]) <= r:
                return True
        return False


def doubled_area(t):
    n = cross3(sub3(t[1], t[0]), sub3(t[2], t[0]))
    return math.sqrt(dot3(n, n))


def area_centroid(tris):
    area, c = 0.0, [0.0, 0.0, 0.0]
    for t in tris:
        a = 0.5 * doubled_area(t)
        area += a
        for r in range(3):
            c[r] += a * (t[0][r] + t[1][r] + t[2][r]) / 3
    return area, [x / area for x in c] if area > 0 else c


def unit_normal(t):
    n = newell(t)
    l = math.sqrt(dot3(n, n))
    return None if l == 0 else (n[0] / l, n[1] / l, n[2] / l)


def surface_check(label, groups, source, claimed, tol, tiles, diag):
    """The independent two-sided surface check of an instanced file (see the module comment)."""
    if len(groups) != len(tiles):
        fail("%s: %d instances, the report has %d tiles" % (label, len(groups), len(tiles)))
    inst = [t for g in groups for t in g]
    # the input's surface: its triangles and, for a polygon, every triangle on its corners (in
    # its cyclic order, so oriented like it): whatever triangulation a reader picks for a
    # non-planar polygon lies in that union, as the lossless match accepts any n-2 triangles on
    # a polygon's corners; above 10 corners the planar region of point_face_distance
    pieces, area_lo, area_hi = [], 0.0, 0.0
    for f in source:
        if len(f) == 3 or len(f) > 10:
            pieces.append(f)
            a = 0.5 * math.sqrt(dot3(newell(f), newell(f)))
            area_lo, area_hi = area_lo + a, area_hi + a
            continue
        corner_tris = [(f[i], f[j], f[k]) for i in range(len(f)) for j in range(i + 1, len(f)) for k in range(j + 1, len(f))]
        pieces += corner_tris
        # any triangulation's area is at least the polygon's vector area and at most the sum of
        # its corner triangles' areas (exact bounds are not needed: planar inputs make lo = area)
        area_lo += 0.5 * math.sqrt(dot3(newell(f), newell(f)))
        area_hi += sum(0.5 * doubled_area(t) for t in corner_tris)
    inp = Surface(pieces, tol)
    out = Surface(inst, tol)
    worst = 0.0
    for k, g in enumerate(groups):  # instance -> input
        a, c = area_centroid(g)
        ta = tiles[k]["area"]
        if abs(a - ta) > 1e-6 * ta + 16 * tol * math.sqrt(max(ta, 0)) + 1e-12 * diag * diag:
            fail("%s: instance %d has area %.9g, its tile %.9g" % (label, k, a, ta))
        if a > 0 and math.dist(c, tiles[k]["centroid"]) > 4 * tol:
            fail("%s: instance %d has its centroid %.3g from its tile's" % (label, k, math.dist(c, tiles[k]["centroid"])))
        for p in {p for t in g for p in t}:
            if not inp.within(p, claimed):
                fail("%s: vertex %r of instance %d is farther than %.3g from the input surface (%.3g)" %
                     (label, p, k, claimed, inp.near(p, tol)[1]))
        for t in g:
            m = tuple(sum(t[i][r] for i in range(3)) / 3 for r in range(3))
            near, best = inp.near(m, tol)
            worst = max(worst, best)
            if not near:
                fail("%s: a triangle centroid of instance %d is %.3g from the input surface" % (label, k, best))
            # orientation: some input triangle under a (not sliver) instance triangle faces the same way
            longest = max(dot3(sub3(t[i], t[j]), sub3(t[i], t[j])) for i, j in ((0, 1), (1, 2), (2, 0)))
            n = unit_normal(t)
            if n is not None and doubled_area(t) > 1e-6 * longest:
                if not any(u is not None and dot3(u, n) > 0.5 for u in (unit_normal(pieces[i]) for i in near)):
                    fail("%s: a triangle of instance %d faces away from the input surface under it" % (label, k))
    for p in {p for t in source for p in t}:  # input -> instances
        if not out.within(p, claimed):
            fail("%s: input vertex %r is farther than %.3g from every instance (%.3g)" % (label, p, claimed, out.near(p, tol)[1]))
    for t in source:  # a triangle's centroid, or a polygon's edge midpoints (on it, convex or not)
        samples = [tuple(sum(q[r] for q in t) / 3 for r in range(3))] if len(t) == 3 else \
            [tuple((t[k][r] + t[(k + 1) % len(t)][r]) / 2 for r in range(3)) for k in range(len(t))]
        for m in samples:
            if not out.within(m, tol):
                fail("%s: an input face's sample point %r is farther than %.3g from every instance" % (label, m, tol))
    inst_area = sum(area_centroid([t])[0] for t in inst)
    # the sum of what each instance's own area test allows: a copy rebuilt from a symmetry
    # region under measured elements meets its neighbouring copies a rounding off, and a surface
    # within tol of the input may differ in area by about tol per unit of its boundary
    slack = sum(16 * tol * math.sqrt(max(t["area"], 0)) for t in tiles)
    if not area_lo * (1 - 1e-6) - slack <= inst_area <= area_hi * (1 + 1e-6) + slack:
        fail("%s: instances cover an area of %.9g, the input %.9g (%.9g with its polygons' largest triangulations)" %
             (label, inst_area, area_lo, area_hi))
    return worst


def order_by_tile(label, groups, tiles, tol):
    """The drawn instances of a hierarchical file come in the order of the expansion: give each
    the tile whose centroid and area it has (nearest centroid among the unassigned tiles)."""
    cell = max(8 * tol, 1e-300)
    grid = {}
    for k, t in enumerate(tiles):
        grid.setdefault(tuple(int(math.floor(c / cell)) for c in t["centroid"]), []).append(k)
    out, taken = [None] * len(tiles), set()
    for g in groups:
        a, c = area_centroid(g)
        key = tuple(int(math.floor(x / cell)) for x in c)
        best, best_d = None, None
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for dz in (-1, 0, 1):
                    for k in grid.get((key[0] + dx, key[1] + dy, key[2] + dz), ()):
                        if k in taken:
                            continue
                        d = math.dist(c, tiles[k]["centroid"]) + abs(a - tiles[k]["area"])
                        if best_d is None or d < best_d:
                            best, best_d = k, d
        if best is None:
            fail("%s: a drawn instance (centroid %r) stands for no tile" % (label, c))
        taken.add(best)
        out[best] = g
    return out


def part_meshes(rep, glb=False):
    """Stored meshes written as a part under their symmetries with fixed triangles (a second
    stored Shape or glTF mesh each), and the Shapes each tile draws (|K|, + 1 for the fixed); in
    scene.glb (glb) only the parts it writes as parts (in_glb), the others whole."""
    def part(m):
        sp = m.get("symmetry_part")
        return sp if sp and (not glb or sp["in_glb"] == "part") else None
    extra = sum(1 for m in rep["meshes"] if part(m) and part(m)["fixed"])
    per_mesh = [part(m)["order"] + (1 if part(m)["fixed"] else 0) if part(m) else 1 for m in rep["meshes"]]
    return extra, sum(per_mesh[t["mesh"]] for t in rep["tiles"])


def hierarchical_x3d(path, fig, rep):
    """scene.x3d written through the hierarchy: every stored mesh once in the document (Shape DEF
    or a plain Shape), every non-root HAG node one Group DEF, the drawn shapes (expanded by
    check_x3d_client's own expander) one per tile."""
    import check_x3d_client as cx
    doc = ET.parse(path).getroot()
    extra, n_drawn = part_meshes(rep)
    stored = [s for s in doc.iter("Shape") if not s.get("USE")]
    n_def = sum(1 for s in stored if s.get("DEF"))
    tris = sum(len(s.find("IndexedTriangleSet").get("index").split()) // 3 for s in stored)
    if len(stored) != fig["stored_meshes"] + extra or tris != fig["stored_triangles"]:
        fail("%s: %d stored shapes (%d DEF) with %d triangles; report %d meshes, %d triangles" %
             (path, len(stored), n_def, tris, fig["stored_meshes"], fig["stored_triangles"]))
    group_defs = [g.get("DEF") for g in doc.iter("Group") if g.get("DEF") and not re.fullmatch(r"M\d+", g.get("DEF"))]
    # one P<k> per node drawn as the base; mesh mode adds the variants P<k>v<j> and their common
    # groups P<k>c<i>; a node every path of which draws a variant has no P<k> of its own
    base_defs = [d for d in group_defs if re.fullmatch(r"P\d+", d)]
    others = [d for d in group_defs if not re.fullmatch(r"P\d+", d)]
    node_ids = set("P%d" % k for k in range(1, rep["hierarchy"]["nodes"]))
    of_node = set(base_defs) | set("P" + re.fullmatch(r"P(\d+)[vc]\d+", d).group(1) for d in others
                                   if re.fullmatch(r"P(\d+)[vc]\d+", d))
    if (len(group_defs) != len(set(group_defs)) or not set(base_defs) <= node_ids or of_node != node_ids or
            any(not re.fullmatch(r"P(\d+)[vc]\d+", d) for d in others)):
        fail("%s: %d pattern groups defined (%d variants or common groups) for %d hierarchy nodes below the root" %
             (path, len(group_defs), len(others), rep["hierarchy"]["nodes"] - 1))
    marks = []
    drawn = cx.x3d_shapes(path, marks)
    if len(drawn) != n_drawn:
        fail("%s: %d shapes drawn, %d expected for %d tiles" % (path, len(drawn), n_drawn, fig["tiles"]))
    return [t for w, _, _ in drawn for t in w], per_tile([w for w, _, _ in drawn], marks)


def per_tile(shapes, marks):
    """The drawn shapes as one group per drawn tile: the shapes one visit of a symmetry part's
    group draws (its part under each element, its fixed triangles) are one tile's."""
    groups = []
    for k, w in enumerate(shapes):
        if marks[k] is not None and k and marks[k - 1] == marks[k]:
            groups[-1] = groups[-1] + w
        else:
            groups.append(list(w))
    return groups


def hierarchical_glb(path, fig, rep):
    import check_x3d_client as cx
    extra, n_drawn = part_meshes(rep, glb=True)
    marks = []
    drawn = cx.glb_shapes(path, marks)
    data = open(path, "rb").read()
    jlen = struct.unpack_from("<I", data, 12)[0]
    n_meshes = len(json.loads(data[20:20 + jlen])["meshes"])
    if len(drawn) != n_drawn or n_meshes != fig["stored_meshes"] + extra:
        fail("%s: %d drawn, %d meshes; report %d tiles, %d stored meshes" % (path, len(drawn), n_meshes, fig["tiles"], fig["stored_meshes"]))
    # glTF mesh i < stored meshes is mesh i (its part when written as one), the fixed triangles' after
    part_mesh = {m["id"] for m in rep["meshes"] if m.get("symmetry_part") and m["symmetry_part"]["in_glb"] == "part"}
    marks = [parent if mesh in part_mesh or mesh >= fig["stored_meshes"] else None for parent, mesh in marks]
    return [t for w, _, _ in drawn for t in w], per_tile([w for w, _, _ in drawn], marks)


def validate(value, schema, root, where="report"):
    """The subset of JSON Schema that docs/schema/report.schema.json uses: type, required,
    properties, items, const, enum, allOf with if/then (if: properties with const), $ref."""
    if "$ref" in schema:
        ref = root
        for part in schema["$ref"].lstrip("#/").split("/"):
            ref = ref[part]
        return validate(value, ref, root, where)
    types = {"object": dict, "array": list, "string": str, "boolean": bool, "integer": int, "number": (int, float)}
    t = schema.get("type")
    if t and (not isinstance(value, types[t]) or (t in ("integer", "number") and isinstance(value, bool))):
        fail("%s: expected %s, got %r" % (where, t, type(value).__name__))
    if "const" in schema and value != schema["const"]:
        fail("%s: expected %r" % (where, schema["const"]))
    if "enum" in schema and value not in schema["enum"]:
        fail("%s: %r is not one of %r" % (where, value, schema["enum"]))
    for sub in schema.get("allOf", []):
        cond = sub.get("if")
        if cond is None:
            validate(value, sub, root, where)
        elif isinstance(value, dict) and all(k in value and value[k] == v.get("const") for k, v in cond["properties"].items()):
            validate(value, sub["then"], root, where)
    if isinstance(value, dict):
        for k in schema.get("required", []):
            if k not in value:
                fail("%s: required key %s missing" % (where, k))
        for k, sub in schema.get("properties", {}).items():
            if k in value:
                validate(value[k], sub, root, where + "." + k)
    if isinstance(value, list) and "items" in schema:
        for i, v in enumerate(value[:200]):
            validate(v, schema["items"], root, "%s[%d]" % (where, i))


def expected_surface_classes(truth):
    """Congruence classes of the truth: a base shape with its originals, re-meshed and mirrored
    copies (mirror images are congruent: an improper isometry maps them); each near-miss mesh
    (a bump, a 1 % scale) is congruent to nothing else."""
    return len({("shape", cp["shape"]) if cp["variant"] in ("original", "remeshed") else ("mesh", cp["mesh"])
                for cp in truth["copies"]})


def main():
    outdir, obj = sys.argv[1], sys.argv[2]
    truth = json.load(open(sys.argv[3])) if len(sys.argv) > 3 else None
    rep = json.load(open(outdir + "/report.json"))
    schema_path = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "docs", "schema", "report.schema.json")
    schema = json.load(open(schema_path))
    validate(rep, schema, schema)
    if rep.get("format") != "tessera.report":
        fail("report.json: wrong format tag")
    surface = rep["check"] == "surface"
    if surface != (rep["options"].get("match") == "surface"):
        fail("report: check %s with match %s" % (rep["check"], rep["options"].get("match")))
    fig, ll = rep["figures"], rep["surface" if surface else "lossless"]
    n_in = rep["input"]["triangles"]
    if not ll["ok"]:
        fail("report says %s.ok = false" % rep["check"])
    if "worst_tolerance_ratio" in ll and not ll["worst_tolerance_ratio"] <= 1:
        fail("report: a tile %.3g times its own tolerance" % ll["worst_tolerance_ratio"])
    keys = ("max_distance_exact", "max_distance_x3d", "max_distance_glb") if surface else \
        ("max_deviation_exact", "max_deviation_x3d", "max_deviation_glb")
    for k in keys + ("max_deviation_flat_x3d", "max_deviation_flat_glb"):
        if not ll[k] <= ll["tolerance"]:
            fail("report: %s %.3g above tolerance %.3g" % (k, ll[k], ll["tolerance"]))
    if surface:
        if ll["tiles_checked"] != fig["tiles"]:
            fail("report: %d of %d tiles checked" % (ll["tiles_checked"], fig["tiles"]))
        flat = ll.get("flat_tiles", 0)  # tiles the fallback wrote flat have a mesh of their own
        if rep["options"].get("mirrors") == "copy":
            # one stored mesh per class and handedness: a class's mirrored tiles share a twin
            # (check_mirrors_copy.py compares it with the --mirrors instance run)
            per_class = {}
            for t in rep["tiles"]:
                per_class.setdefault(t["class"], set()).add(t["mesh"])
            if not flat and any(len(v) > 2 for v in per_class.values()):
                fail("report: match = surface, --mirrors copy: a class drawn from more than two stored meshes")
        else:
            if flat and fig["stored_meshes"] > fig["classes"] + flat:
                fail("report: match = surface, %d stored meshes for %d classes and %d flat tiles" % (fig["stored_meshes"], fig["classes"], flat))
            if not flat and fig["stored_meshes"] != fig["classes"] or not flat and any(m["instances"] != sum(1 for t in rep["tiles"] if t["class"] == m["class"])
                                                                                       for m in rep["meshes"]):
                fail("report: match = surface, but %d stored meshes for %d classes" % (fig["stored_meshes"], fig["classes"]))
    elif ll["triangles_reconstructed_x3d"] != n_in or ll["triangles_reconstructed_glb"] != n_in:
        fail("report: not every triangle reconstructed")
    if len(rep["tiles"]) != fig["tiles"] or len(rep["meshes"]) != fig["stored_meshes"]:
        fail("report: tile or mesh table length disagrees with the figures")
    if sum(1 for t in rep["tiles"] if t["mirrored"]) != fig["mirrored_instances"]:
        fail("report: mirrored flags disagree with mirrored_instances")
    stored_of = [m["symmetry_part"]["stored_triangles"] if "symmetry_part" in m else m["triangles"] for m in rep["meshes"]]
    if sum(stored_of) != fig["stored_triangles"] or sum(m["triangles"] for m in rep["meshes"]) != \
            fig["stored_triangles_without_symmetry"]:
        fail("report: mesh triangles do not sum to stored_triangles (symmetry parts counted as stored)")
    for m in rep["meshes"]:  # a part under K: |K| copies of the part and the fixed triangles are the mesh
        sp = m.get("symmetry_part")
        if sp and sp["remeshed"]:  # new triangles cut from the mesh's: only surface mode draws them
            if (rep["options"]["match"] != "surface" or sp["fixed"] or sp["order"] < 2 or sp["self_maps"] < sp["order"] or
                    sp["stored_triangles"] != len(sp["part"]) or not all(0 <= t < m["triangles"] for t in sp["part"])):
                fail("report: mesh %d: re-meshed symmetry part %r inconsistent" % (m["id"], sp))
        elif sp and (len(sp["part"]) * sp["order"] + len(sp["fixed"]) != m["triangles"] or
                   sp["stored_triangles"] != len(sp["part"]) + len(sp["fixed"]) or sp["order"] < 2 or
                   sp["self_maps"] < sp["order"] or len(set(sp["part"]) | set(sp["fixed"])) != len(sp["part"]) + len(sp["fixed"])):
            fail("report: mesh %d: symmetry part %r inconsistent with its %d triangles" % (m["id"], sp, m["triangles"]))
    n_part_meshes = part_meshes(rep, glb=True)[0]
    if fig["symmetry_compressed_meshes"] != sum(1 for m in rep["meshes"] if "symmetry_part" in m):
        fail("report: symmetry_compressed_meshes disagrees with the meshes")

    source = read_obj(obj)
    if sum(len(f) - 2 for f in source) != n_in:
        fail("input: %d triangles read here, the report says %d" % (sum(len(f) - 2 for f in source), n_in))
    tol = ll["tolerance"]
    # each file is matched at the deviation the report claims for it (a little slack for the
    # rounding of this script), which must itself be within the tolerance: a tighter check,
    # and unambiguous where triangles are smaller than the tolerance
    diag = rep["input"]["diagonal"]
    # float32 files: a reader's own float32 arithmetic (quaternion to matrix, matrix times point)
    # adds a few float32 roundings of the coordinates' magnitude
    f32 = 8 * 2.0 ** -24 * max(abs(x) for f in source for p in f for x in p)

    def claimed(key, float32=False):
        return min(tol, 1.01 * ll[key] + 1e-12 * diag + (f32 if float32 else 0))

    hier = rep["options"].get("hierarchy", "none") != "none"
    if hier != ("hierarchy" in rep) or hier != ll.get("through_hierarchy", False):
        fail("report: options.hierarchy %s, hierarchy object %s, check through the hierarchy %s" %
             (rep["options"].get("hierarchy"), "hierarchy" in rep, ll.get("through_hierarchy")))
    if hier:
        hf = rep["hierarchy"]
        if ll["tiles_drawn"] != fig["tiles"] or hf["cost_flat"] != n_in or not hf["compression"] > 0 or \
                abs(hf["compression"] - hf["cost_flat"] / hf["cost"]) > 1e-9 * hf["compression"]:
            fail("report: hierarchy figures %r inconsistent" % hf)
        for name in ("hierarchy.json", "hierarchy.dot", "hierarchy.svg"):
            if not os.path.getsize(os.path.join(outdir, name)):
                fail(name + " missing or empty")
        hj = json.load(open(os.path.join(outdir, "hierarchy.json")))
        if hj["figures"]["nodes"] != hf["nodes"] or hj["figures"]["depth"] != hf["depth"]:
            fail("hierarchy.json and report.json disagree")
        tris, groups = hierarchical_x3d(outdir + "/scene.x3d", fig, rep)
        c = {"groups": order_by_tile("scene.x3d", groups, rep["tiles"], tol) if surface else groups}
    else:
        tris, c = x3d_triangles(outdir + "/scene.x3d")
    if hier:
        pass
    elif c["DEF"] + c["plain"] != fig["stored_meshes"] or c["USE"] != fig["tiles"] - fig["stored_meshes"]:
        fail("scene.x3d: %d DEF + %d plain / %d USE, expected %d / %d" % (c["DEF"], c["plain"], c["USE"], fig["stored_meshes"],
                                                                          fig["tiles"] - fig["stored_meshes"]))
    if not hier and (c["mirrored"] != fig["mirrored_instances"] or c["stored_triangles"] != fig["stored_triangles"]):
        fail("scene.x3d: %d mirrored transforms, %d stored triangles; report %d, %d" %
             (c["mirrored"], c["stored_triangles"], fig["mirrored_instances"], fig["stored_triangles"]))
    measured = {}
    if surface:
        measured["x3d"] = surface_check("scene.x3d", c["groups"], source, claimed("max_distance_x3d"), tol, rep["tiles"], diag)
    else:
        match("scene.x3d", tris, source, claimed("max_deviation_x3d"), oriented=True)
    tris, c = x3d_triangles(outdir + "/flat.x3d")
    if c["DEF"] or c["USE"] or c["plain"] != fig["tiles"] or c["stored_triangles"] != n_in:
        fail("flat.x3d: not a flat copy of the input")
    match("flat.x3d", tris, source, claimed("max_deviation_flat_x3d"), oriented=True)

    if hier:
        tris, groups = hierarchical_glb(outdir + "/scene.glb", fig, rep)
        c = {"groups": order_by_tile("scene.glb", groups, rep["tiles"], tol) if surface else groups}
    else:
        tris, c = glb_triangles(outdir + "/scene.glb")
    if not hier and (c["meshes"] != fig["stored_meshes"] + n_part_meshes or c["nodes"] != fig["tiles"] or
                     c["mirrored"] != fig["mirrored_instances"]):
        fail("scene.glb: %r disagrees with the report" % {k: v for k, v in c.items() if k != "groups"})
    if surface:
        measured["glb"] = surface_check("scene.glb", c["groups"], source, claimed("max_distance_glb", True), tol, rep["tiles"],
                                        diag)
    else:
        match("scene.glb", tris, source, claimed("max_deviation_glb", True), oriented=True)
    tris, c = glb_triangles(outdir + "/flat.glb")
    if c["stored_triangles"] != n_in or c["mirrored"]:
        fail("flat.glb: not a flat copy of the input")
    match("flat.glb", tris, source, claimed("max_deviation_flat_glb", True), oriented=True)

    if truth:
        if fig["tiles"] != len(truth["copies"]):
            fail("%d tiles, the scene has %d copies" % (fig["tiles"], len(truth["copies"])))
        if surface:
            want = expected_surface_classes(truth)
            if fig["stored_meshes"] != want or fig["classes"] != want:
                fail("match = surface: %d stored meshes, %d classes; the truth has %d congruence classes" %
                     (fig["stored_meshes"], fig["classes"], want))
        else:
            used = sorted({cp["mesh"] for cp in truth["copies"]})
            tri = {m["id"]: m["triangles"] for m in truth["meshes"]}
            optimum_meshes, optimum_tris = len(used), sum(tri[i] for i in used)
            # the optimum of tile-level instancing, which symmetry parts can only lower further
            whole = fig["stored_triangles_without_symmetry"]
            if fig["stored_meshes"] != optimum_meshes or whole != optimum_tris or fig["stored_triangles"] > whole:
                fail("%d stored meshes / %d triangles (%d with symmetry parts); the optimum of tile instancing is %d / %d" %
                     (fig["stored_meshes"], whole, fig["stored_triangles"], optimum_meshes, optimum_tris))
    extra = ""
    if surface:
        extra = ", surface check: centroid distances up to %.3g (x3d) / %.3g (glb), bound %.3g" % (measured["x3d"], measured["glb"], tol)
    print("check_analyze: %s ok (%s): %d tiles, %d meshes (%d mirrored instances), tiles per mesh %.2f:1, triangles %.3f:1, "
          "X3D %.2f:1, GLB %.2f:1%s" %
          (outdir, rep["check"], fig["tiles"], fig["stored_meshes"], fig["mirrored_instances"], fig["tiles"] / fig["stored_meshes"],
           fig["triangle_compression"], fig["x3d"]["ratio"], fig["glb"]["ratio"], extra))


if __name__ == "__main__":
    main()
