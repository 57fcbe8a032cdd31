#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Independent check of a `tessera analyze` output directory (used by tests/test_analyze.sh).

It re-reads the written files rather than trusting report.json:
  * report.json: valid against docs/schema/report.schema.json; lossless.ok, deviations within the tolerance, every triangle rebuilt;
  * scene.x3d / flat.x3d: well-formed XML; one DEF per stored mesh, one USE per other tile,
    mirrored Transforms (negative determinant) counted; both files expanded into world
    triangles and matched one to one against the input OBJ within the tolerance;
  * scene.glb / flat.glb: GLB container, one glTF mesh per stored mesh, one node per tile,
    negative-determinant node matrices counted, expanded and matched against the input with
    the glTF winding rule (a node with a negative determinant flips the winding);
  * with a generator truth file: stored meshes and stored triangles equal the optimum of
    tile-level instancing (one per distinct mesh used by some copy).
usage: check_analyze.py OUTDIR INPUT.obj [TRUTH.json]      exit 1 on the first failure
"""
import json
import math
import os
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

    def walk(node, M, t):
        for ch in node:
            if ch.tag == "Transform":
                tr = floats(ch.get("translation", "0 0 0"))
                R = axis_angle(*floats(ch.get("rotation", "0 0 1 0")))
                S = floats(ch.get("scale", "1 1 1"))
                L = [[R[r][c] * S[c] for c in range(3)] for r in range(3)]
                if det3(L) < 0:
                    counts["mirrored"] += 1
                walk(ch, matmul(M, L), apply(M, t, tr))
            elif ch.tag == "Shape":
                if ch.get("USE"):
                    counts["USE"] += 1
                    local = defs.get(ch.get("USE"))
                    if local is None:
                        fail(path + ": USE of an undefined DEF " + ch.get("USE"))
                else:
                    local = shape_tris(ch)
                    if ch.get("DEF"):
                        counts["DEF"] += 1
                        defs[ch.get("DEF")] = local
                    else:  # a tile without copies, in world coordinates
                        counts["plain"] += 1
                    counts["stored_triangles"] += len(local)
                flip = det3(M) < 0  # the winding rule of glTF, which viewers also apply to X3D
                for tri in local:
                    w = [apply(M, t, p) for p in tri]
                    tris.append((w[0], w[2], w[1]) if flip else tuple(w))
            else:
                walk(ch, M, t)

    walk(scene, [[1, 0, 0], [0, 1, 0], [0, 0, 1]], (0.0, 0.0, 0.0))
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
    tris, mirrored, nodes_with_mesh = [], 0, 0
    for node in gltf["nodes"]:
        if "children" in node:
            fail(path + ": unexpected node hierarchy")
        if "mesh" not in node:
            continue
        nodes_with_mesh += 1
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
        flip = det3(M) < 0
        mirrored += flip
        for tri in mesh_tris[node["mesh"]]:
            w = [apply(M, t, p) for p in tri]
            tris.append((w[0], w[2], w[1]) if flip else tuple(w))
    return tris, {"meshes": len(gltf["meshes"]), "nodes": nodes_with_mesh, "mirrored": mirrored, "stored_triangles": stored}


def match(label, produced, source, tol, oriented):
    if len(produced) != sum(len(f) - 2 for f in source):
        fail("%s: %d triangles, the input has %d" % (label, len(produced), sum(len(f) - 2 for f in source)))
    m = Matcher(source, tol)
    for t in produced:
        if not m.take(t, oriented):
            fail("%s: a triangle %r matches no input triangle within %.3g" % (label, t, tol))
    if m.missing():
        fail("%s: %d input triangles missing" % (label, m.missing()))


def validate(value, schema, root, where="report"):
    """The subset of JSON Schema that docs/schema/report.schema.json uses: type, required,
    properties, items, const, $ref."""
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


def main():
    outdir, obj = sys.argv[1], sys.argv[2]
    truth = json.load(open(sys.argv[3])) if len(sys.argv) > 3 else None
    rep = json.load(open(outdir + "/report.json"))
    schema_path = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "docs", "schema", "report.schema.json")
    schema = json.load(open(schema_path))
    validate(rep, schema, schema)
    if rep.get("format") != "tessera.report":
        fail("report.json: wrong format tag")
    fig, ll = rep["figures"], rep["lossless"]
    n_in = rep["input"]["triangles"]
    if not ll["ok"]:
        fail("report says lossless.ok = false")
    for k in ("max_deviation_exact", "max_deviation_x3d", "max_deviation_glb"):
        if not ll[k] <= ll["tolerance"]:
            fail("report: %s %.3g above tolerance %.3g" % (k, ll[k], ll["tolerance"]))
    if ll["triangles_reconstructed_x3d"] != n_in or ll["triangles_reconstructed_glb"] != n_in:
        fail("report: not every triangle reconstructed")
    if len(rep["tiles"]) != fig["tiles"] or len(rep["meshes"]) != fig["stored_meshes"]:
        fail("report: tile or mesh table length disagrees with the figures")
    if sum(1 for t in rep["tiles"] if t["mirrored"]) != fig["mirrored_instances"]:
        fail("report: mirrored flags disagree with mirrored_instances")
    if sum(m["triangles"] for m in rep["meshes"]) != fig["stored_triangles"]:
        fail("report: mesh triangles do not sum to stored_triangles")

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

    tris, c = x3d_triangles(outdir + "/scene.x3d")
    if c["DEF"] + c["plain"] != fig["stored_meshes"] or c["USE"] != fig["tiles"] - fig["stored_meshes"]:
        fail("scene.x3d: %d DEF + %d plain / %d USE, expected %d / %d" % (c["DEF"], c["plain"], c["USE"], fig["stored_meshes"],
                                                                          fig["tiles"] - fig["stored_meshes"]))
    if c["mirrored"] != fig["mirrored_instances"] or c["stored_triangles"] != fig["stored_triangles"]:
        fail("scene.x3d: %d mirrored transforms, %d stored triangles; report %d, %d" %
             (c["mirrored"], c["stored_triangles"], fig["mirrored_instances"], fig["stored_triangles"]))
    match("scene.x3d", tris, source, claimed("max_deviation_x3d"), oriented=True)
    tris, c = x3d_triangles(outdir + "/flat.x3d")
    if c["DEF"] or c["USE"] or c["plain"] != fig["tiles"] or c["stored_triangles"] != n_in:
        fail("flat.x3d: not a flat copy of the input")
    match("flat.x3d", tris, source, claimed("max_deviation_flat_x3d"), oriented=True)

    tris, c = glb_triangles(outdir + "/scene.glb")
    if c["meshes"] != fig["stored_meshes"] or c["nodes"] != fig["tiles"] or c["mirrored"] != fig["mirrored_instances"]:
        fail("scene.glb: %r disagrees with the report" % c)
    match("scene.glb", tris, source, claimed("max_deviation_glb", True), oriented=True)
    tris, c = glb_triangles(outdir + "/flat.glb")
    if c["stored_triangles"] != n_in or c["mirrored"]:
        fail("flat.glb: not a flat copy of the input")
    match("flat.glb", tris, source, claimed("max_deviation_flat_glb", True), oriented=True)

    if truth:
        used = sorted({cp["mesh"] for cp in truth["copies"]})
        tri = {m["id"]: m["triangles"] for m in truth["meshes"]}
        optimum_meshes, optimum_tris = len(used), sum(tri[i] for i in used)
        if fig["stored_meshes"] != optimum_meshes or fig["stored_triangles"] != optimum_tris:
            fail("%d stored meshes / %d triangles; the optimum is %d / %d" %
                 (fig["stored_meshes"], fig["stored_triangles"], optimum_meshes, optimum_tris))
        if fig["tiles"] != len(truth["copies"]):
            fail("%d tiles, the scene has %d copies" % (fig["tiles"], len(truth["copies"])))
    print("check_analyze: %s ok: %d tiles, %d meshes (%d mirrored instances), triangles %.3f:1, X3D %.2f:1, GLB %.2f:1" %
          (outdir, fig["tiles"], fig["stored_meshes"], fig["mirrored_instances"], fig["triangle_compression"],
           fig["x3d"]["ratio"], fig["glb"]["ratio"]))


if __name__ == "__main__":
    main()
