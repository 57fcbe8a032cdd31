#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Checks what Blender made of a `tessera analyze` scene.glb (used by tests/test_blender_import.sh)
against the input soup, read here from the OBJ itself. BLENDER.json (+ BLENDER.npz) is written by
tests/blender/import_glb.py inside Blender.

  a. Blender's mesh datablocks are the stored meshes: their number equals report.json's
     figures.stored_meshes and the glTF file's meshes, and the objects per datablock are, as a
     multiset, the nodes per glTF mesh and the tiles per stored mesh of report.json;
  b. Blender's mesh objects are the drawn tiles: their number equals figures.tiles, the glTF
     nodes with a mesh and (without degenerate faces) the tiles counted here from the input
     (edge-connected components over the welded corners); after (c), every object's triangles lie
     on one input tile and every tile is drawn by exactly one object. A stored mesh written as a
     part under its symmetries (report.json's meshes[].symmetry_part) counts as its part's
     datablock, used |K| times per tile, and its fixed triangles' datablock, once per tile: its
     tiles are then drawn by |K| (+ 1) objects each;
  c. the world-space triangles of every mesh object (its datablock's triangles under its world
     matrix, brought back from Blender's Z-up frame to glTF's Y-up one, the corner order reversed
     where the world matrix has a negative determinant: the glTF rule, which Blender follows by
     flipping the front face of a negatively scaled object) equal the input's triangles one to
     one, each corner within TOL (Euclidean) of its input corner, a cyclic rotation of its corners
     allowed but not a reversal; a polygon of n corners takes n-2 triangles of its corners facing
     like its Newell normal whose vector areas add up to its own. TOL is REL x the diagonal (REL
     default 1e-6, tessera's default ε, which is relative to a tile's diagonal, so at most that
     of the scene) plus 64 float32 spacings of the largest input coordinate (scene.glb's float32
     positions and node transforms, composed by Blender in float32). Less what Blender's mesh
     validation drops, predicted here from the input alone: with the corners welded at
     report.json's options.weld_tolerance (the transitive closure of "within that distance",
     computed here), a triangle with two equal welded corners, and every triangle whose welded
     corners repeat an earlier triangle's (in any order; such triangles share their edges, hence
     their tile and stored mesh): Blender keeps one of each such set, whichever winding;
  d. the mirrored objects (world matrix of negative determinant; --mirrored requires at least one):
     the face normals Blender computed, taken to world space by Blender's normal matrix (the
     inverse transpose of the world matrix), point like the normals of the input triangles each
     face was matched to in (c).

--negative-controls breaks copies of Blender's data in memory and requires each to fail the check
it targets: an extra datablock (a), an object drawn twice (b), a face dropped, a face added twice,
a vertex moved by 3 TOL along each axis, a mesh's faces reversed, a face replaced by a copy of
another, the mirror of a mirrored object taken away (c), the normals of a mirrored object turned
over, its triangles left as they are (d).

usage: check_blender_import.py INPUT.obj OUTDIR BLENDER.json [--tolerance REL] [--mirrored]
       [--negative-controls]            exit 1 on the first failure"""
import json
import struct
import sys
import time

import numpy as np

# a generic direction: sorting by the projection on it gives short candidate ranges even where
# the scene is full of axis-aligned, coplanar geometry
DIRECTION = np.array([0.6177, 0.5117, 0.5970]) / np.linalg.norm([0.6177, 0.5117, 0.5970])


class CheckFailed(Exception):
    def __init__(self, check, msg):
        super().__init__("%s: %s" % (check, msg))
        self.check = check


def read_obj(path):
    """Positions (float64, as written) and faces (lists of 0-based position indices)."""
    verts, faces = [], []
    with open(path, errors="replace") as f:
        for line in f:
            if line.startswith("v ") or line.startswith("v\t"):
                verts.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("f ") or line.startswith("f\t"):
                idx = []
                for tok in line.split()[1:]:
                    i = int(tok.split("/")[0])
                    idx.append(i - 1 if i > 0 else len(verts) + i)
                faces.append(idx)
    return np.array(verts, dtype=np.float64).reshape(-1, 3), faces


def read_glb_json(path):
    with open(path, "rb") as f:
        head = f.read(20)
        magic, _, _, chunk_len, chunk_type = struct.unpack("<4sIIII", head)
        if magic != b"glTF" or chunk_type != 0x4E4F534A:
            raise CheckFailed("a", "%s is not a GLB with a JSON chunk" % path)
        return json.loads(f.read(chunk_len))


def close_pairs(P, tol):
    """Index pairs (i < j) of rows of P (distinct points) within Euclidean distance tol."""
    if tol <= 0 or len(P) < 2:
        return np.empty((0, 2), dtype=np.int64)
    s = P @ DIRECTION
    order = np.argsort(s, kind="stable")
    ss = s[order]
    hi = np.searchsorted(ss, ss + tol, side="right")
    counts = hi - np.arange(len(ss)) - 1
    first = np.repeat(np.arange(len(ss)), counts)
    offs = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    second = first + 1 + offs
    a, b = order[first], order[second]
    keep = np.einsum("ij,ij->i", P[a] - P[b], P[a] - P[b]) <= tol * tol
    return np.stack([a[keep], b[keep]], axis=1)


def union_find(n, pairs):
    parent = list(range(n))

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for a, b in pairs.tolist():
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    return np.array([find(x) for x in range(n)], dtype=np.int64)


def weld(V, tol):
    """The welded vertex of every position: exact duplicates merged, then the transitive closure
    of 'within tol' (Euclidean) over the distinct positions."""
    U, inv = np.unique(V, axis=0, return_inverse=True)
    root = union_find(len(U), close_pairs(U, tol))
    _, lab = np.unique(root, return_inverse=True)
    return lab[inv.reshape(-1)]


def cross(a, b):
    return np.cross(a, b)


def newell(P):
    n = np.zeros(3)
    for i in range(len(P)):
        a, b = P[i], P[(i + 1) % len(P)]
        n += np.array([(a[1] - b[1]) * (a[2] + b[2]), (a[2] - b[2]) * (a[0] + b[0]), (a[0] - b[0]) * (a[1] + b[1])])
    return n


class Input:
    """The input soup, what Blender must keep of it, its tiles, and the candidate triangles the
    world triangles are matched against (grouped: a group takes `cap` world triangles)."""

    def __init__(self, obj_path, weld_tol):
        t0 = time.monotonic()
        self.V, faces = read_obj(obj_path)
        if not faces:
            raise CheckFailed("c", "%s has no faces" % obj_path)
        lo, hi = self.V.min(axis=0), self.V.max(axis=0)
        self.diagonal = float(np.linalg.norm(hi - lo))
        W = weld(self.V, weld_tol)
        self.welded_vertices = int(W.max()) + 1
        tri = [f for f in faces if len(f) == 3]
        polys = [f for f in faces if len(f) > 3]
        if any(len(f) < 3 for f in faces):
            raise CheckFailed("c", "%s: a face with fewer than 3 corners" % obj_path)
        self.faces = len(faces)
        self.soup_triangles = len(tri) + sum(len(f) - 2 for f in polys)
        T = np.array(tri, dtype=np.int64).reshape(-1, 3)
        TW = W[T]
        repeated = (TW[:, 0] == TW[:, 1]) | (TW[:, 1] == TW[:, 2]) | (TW[:, 0] == TW[:, 2])
        self.repeated_corner = int(repeated.sum())
        keep = np.nonzero(~repeated)[0]
        keys = np.sort(TW[keep], axis=1)
        _, gid, gsize = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
        gid = gid.reshape(-1)
        self.duplicates = int(len(keep) - len(gsize))  # triangles repeating an earlier one's corners
        self.duplicate_sets = int((gsize > 1).sum())
        n_groups = len(gsize)
        cand_corners = [self.V[T[keep]]]
        cand_group = [gid]
        cap = [np.ones(n_groups, dtype=np.int64)]
        # polygons: every triple of corners, facing like the polygon's Newell normal
        self.poly_groups = {}  # group -> (Newell vector area x2, corner positions)
        tri_keys = {tuple(k) for k in keys.tolist()}
        poly_keys = set()
        g = n_groups
        extra_c, extra_g, extra_cap = [], [], []
        for f in polys:
            w = W[f].tolist()
            if len(set(w)) < len(w):
                raise CheckFailed("c", "a polygon with two equal welded corners (%s): what Blender keeps of it is not predicted" %
                                  [self.V[i].tolist() for i in f])
            P = self.V[f]
            nrm = newell(P)
            for i in range(len(f)):
                for j in range(i + 1, len(f)):
                    for k in range(j + 1, len(f)):
                        key = tuple(sorted((w[i], w[j], w[k])))
                        if key in tri_keys or key in poly_keys:
                            raise CheckFailed("c", "a polygon's triangle repeats another face's corners: Blender's drops not predicted")
                        poly_keys.add(key)
                        a, b, c = P[i], P[j], P[k]
                        extra_c.append([a, b, c] if np.dot(cross(b - a, c - a), nrm) >= 0 else [a, c, b])
                        extra_g.append(g)
            self.poly_groups[g] = (nrm, P)
            extra_cap.append(len(f) - 2)
            g += 1
        if extra_c:
            cand_corners.append(np.array(extra_c))
            cand_group.append(np.array(extra_g, dtype=np.int64))
            cap.append(np.array(extra_cap, dtype=np.int64))
        self.cand = np.concatenate(cand_corners).reshape(-1, 3, 3)
        self.cand_group = np.concatenate(cand_group)
        self.cap = np.concatenate(cap)
        self.n_groups = g
        self.expected = self.soup_triangles - self.repeated_corner - self.duplicates
        # the normal of every candidate (what (d) compares with)
        e1, e2 = self.cand[:, 1] - self.cand[:, 0], self.cand[:, 2] - self.cand[:, 0]
        self.cand_normal = cross(e1, e2)
        # tiles: edge-connected components over the welded corners of the non-degenerate faces
        # (a repeated welded corner or |e1 x e2| <= 1e-12 |e1| |e2|: they connect nothing)
        tri_deg = repeated.copy()
        if len(T):
            a, b, c = self.V[T[:, 0]], self.V[T[:, 1]], self.V[T[:, 2]]
            tri_deg |= np.linalg.norm(cross(b - a, c - a), axis=1) <= 1e-12 * np.linalg.norm(b - a, axis=1) * np.linalg.norm(c - a, axis=1)
        face_w = [TW[i].tolist() for i in range(len(T))] + [W[f].tolist() for f in polys]
        face_deg = tri_deg.tolist() + [False] * len(polys)
        self.degenerate = int(sum(face_deg))
        ea, eb, ef = [], [], []
        for fi, w in enumerate(face_w):
            if face_deg[fi]:
                continue
            for i in range(len(w)):
                x, y = w[i], w[(i + 1) % len(w)]
                ea.append(min(x, y))
                eb.append(max(x, y))
                ef.append(fi)
        ea, eb, ef = np.array(ea), np.array(eb), np.array(ef)
        order = np.lexsort((eb, ea))
        same = (ea[order][1:] == ea[order][:-1]) & (eb[order][1:] == eb[order][:-1])
        pairs = np.stack([ef[order][:-1][same], ef[order][1:][same]], axis=1)
        root = union_find(len(face_w), pairs)
        nondeg = ~np.array(face_deg)
        _, tile = np.unique(root[nondeg], return_inverse=True)
        face_tile = np.full(len(face_w), -1, dtype=np.int64)
        face_tile[nondeg] = tile.reshape(-1)
        self.tiles = int(tile.max()) + 1 if len(tile) else 0
        # the tile of each group (-1: a degenerate face's)
        self.group_tile = np.full(self.n_groups, -1, dtype=np.int64)
        self.group_tile[gid] = face_tile[keep]
        for j, g in enumerate(range(n_groups, self.n_groups)):
            self.group_tile[g] = face_tile[len(T) + j]
        self.seconds = time.monotonic() - t0

    def tolerance(self, rel):
        return rel * self.diagonal + 64 * 2.0 ** -24 * float(np.abs(self.V).max())


# glTF's +Y up in Blender's +Z up frame (the importer's conversion): Blender (x, y, z) is glTF (x, z, -y)
TO_GLTF = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


class Blender:
    def __init__(self, json_path):
        with open(json_path) as f:
            self.info = json.load(f)
        z = np.load(json_path[:-len(".json")] + ".npz")
        self.meshes = [(z["v%d" % i].astype(np.float64), z["f%d" % i].astype(np.int64), z["n%d" % i].astype(np.float64))
                       for i in range(self.info["mesh_datablocks"])]
        self.objects = [(o["name"], o["mesh_index"], np.array(o["matrix_world"], dtype=np.float64)) for o in self.info["objects"]]

    def copy(self):
        c = Blender.__new__(Blender)
        c.info = dict(self.info)
        c.meshes = list(self.meshes)
        c.objects = list(self.objects)
        return c

    def world(self):
        """World triangles in glTF's frame (glTF winding rule applied), the object and face of
        each, and the world normals of Blender's face normals by the normal matrix."""
        tris, obj, face, nrm = [], [], [], []
        for oi, (_, mi, M) in enumerate(self.objects):
            V, F, N = self.meshes[mi]
            if not len(F):
                continue
            A = TO_GLTF @ M[:3, :3]
            t = TO_GLTF @ M[:3, 3]
            P = V @ A.T + t
            if np.linalg.det(A) < 0:
                F = F[:, [0, 2, 1]]
            tris.append(P[F])
            obj.append(np.full(len(F), oi))
            face.append(np.arange(len(F)))
            nrm.append(N @ (TO_GLTF @ np.linalg.inv(M[:3, :3]).T).T)
        return (np.concatenate(tris), np.concatenate(obj), np.concatenate(face), np.concatenate(nrm))


def grid_pairs(P, Q, tol):
    """Index pairs (i, j) with |P[i] - Q[j]| <= tol (Euclidean) possible: Q sorted into cubic
    cells of side 2 tol, each P[i] looking into the (at most 8) cells its tol-ball reaches. Returns
    an iterator of (i, j) chunks of bounded size."""
    h = 2.0 * tol
    base = np.minimum(P.min(axis=0), Q.min(axis=0))
    cq = np.floor((Q - base) / h).astype(np.int64)
    span = int(max(cq.max(), np.floor((P - base) / h).max())) + 3
    if span ** 3 >= 2 ** 62:
        raise CheckFailed("c", "the tolerance %.3g is too small for a grid over this scene" % tol)

    def key(c):
        return (c[:, 0] + 1) + span * ((c[:, 1] + 1) + span * (c[:, 2] + 1))

    kq = key(cq)
    order = np.argsort(kq, kind="stable")
    ks = kq[order]
    u = (P - base) / h
    cp = np.floor(u).astype(np.int64)
    f = u - cp
    budget = 400_000  # candidate pairs per chunk (a few tens of MB)
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            for dz in (-1, 0, 1):
                d = np.array([dx, dy, dz])
                # the neighbour across a face is reached only from within tol (half a cell) of it
                reach = np.ones(len(P), dtype=bool)
                for a in range(3):
                    if d[a] < 0:
                        reach &= f[:, a] * h <= tol
                    elif d[a] > 0:
                        reach &= (1 - f[:, a]) * h <= tol
                owner = np.nonzero(reach)[0]
                k = key(cp[owner] + d)
                lo = np.searchsorted(ks, k, side="left")
                hi = np.searchsorted(ks, k, side="right")
                some = hi > lo
                lo, hi, owner = lo[some], hi[some], owner[some]
                start = 0
                while start < len(lo):
                    cum = np.cumsum(hi[start:] - lo[start:])
                    end = min(len(lo), start + max(1, int(np.searchsorted(cum, budget, side="right"))))
                    counts = hi[start:end] - lo[start:end]
                    offs = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
                    yield np.repeat(owner[start:end], counts), order[np.repeat(lo[start:end], counts) + offs]
                    start = end


def match(inp, B, tol):
    """Candidate (world triangle, group) pairs within tol under a cyclic rotation of the corners:
    arrays b, group, candidate, distance (one row per pair, the nearest candidate of the group)."""
    out_b, out_c, out_d = [], [], []
    cb, cc = B.mean(axis=1), inp.cand.mean(axis=1)
    for bi, ci in grid_pairs(cb, cc, tol):
        # corners within tol put the centroids within tol: the cheap test first
        near = np.einsum("ij,ij->i", cb[bi] - cc[ci], cb[bi] - cc[ci]) <= tol * tol
        bi, ci = bi[near], ci[near]
        Bb, Cc = B[bi], inp.cand[ci]
        best = None
        for r in range(3):
            d = np.linalg.norm(Bb - Cc[:, [r, (r + 1) % 3, (r + 2) % 3]], axis=2).max(axis=1)
            best = d if best is None else np.minimum(best, d)
        keep = best <= tol
        out_b.append(bi[keep])
        out_c.append(ci[keep])
        out_d.append(best[keep])
    if not out_b:
        return (np.empty(0, np.int64),) * 3 + (np.empty(0),)
    b, c, d = np.concatenate(out_b), np.concatenate(out_c), np.concatenate(out_d)
    g = inp.cand_group[c]
    # the nearest candidate per (b, group)
    o = np.lexsort((d, g, b))
    b, g, c, d = b[o], g[o], c[o], d[o]
    first = np.ones(len(b), dtype=bool)
    first[1:] = (b[1:] != b[:-1]) | (g[1:] != g[:-1])
    return b[first], g[first], c[first], d[first]


def assign(inp, nb, b, g, c, d, describe):
    """One group per world triangle, each group taking exactly its capacity (b-matching by
    augmenting paths where a world triangle has several groups, nearest first). b is sorted (as
    match returns it). Returns the candidate of every world triangle and the largest corner
    distance."""
    per_b = np.bincount(b, minlength=nb)
    if (per_b == 0).any():
        lost = np.nonzero(per_b == 0)[0]
        raise CheckFailed("c", "%d of Blender's %d world triangles match no input triangle within the tolerance (first: %s)" %
                          (len(lost), nb, describe(lost[0])))
    chosen = np.full(nb, -1, dtype=np.int64)
    dist = np.zeros(nb)
    single = per_b[b] == 1
    chosen[b[single]] = c[single]
    dist[b[single]] = d[single]
    load = np.bincount(g[single], minlength=inp.n_groups)
    over = np.nonzero(load > inp.cap)[0]
    if len(over):
        raise CheckFailed("c", "%d input faces drawn more often than they are in the input (first: %s drawn %d times, expected %d)" %
                          (len(over), inp.cand[inp.cand_group == over[0]][0].tolist(), load[over[0]], inp.cap[over[0]]))
    multi = np.nonzero(per_b > 1)[0]
    if len(multi):
        row = np.searchsorted(b, np.arange(nb + 1))  # the rows of world triangle k: row[k]:row[k + 1]

        def opts(bb):
            r = slice(row[bb], row[bb + 1])
            o = np.argsort(d[r], kind="stable")
            return zip(d[r][o].tolist(), g[r][o].tolist(), c[r][o].tolist())

        held = {}  # group -> world triangles of multi assigned to it
        where = {}

        def room(gg):
            return inp.cap[gg] - load[gg] - len(held.get(gg, ()))

        def augment(bb, seen):
            for dd, gg, cc in opts(bb):
                if gg in seen:
                    continue
                seen.add(gg)
                if room(gg) > 0:
                    held.setdefault(gg, []).append(bb)
                    where[bb] = (gg, cc, dd)
                    return True
                for other in list(held.get(gg, ())):
                    if augment(other, seen):
                        held[gg].remove(other)
                        held[gg].append(bb)
                        where[bb] = (gg, cc, dd)
                        return True
            return False

        sys.setrecursionlimit(max(10000, 4 * len(multi)))
        for bb in multi.tolist():
            if not augment(bb, set()):
                raise CheckFailed("c", "Blender's world triangles cannot be matched one to one with the input's (%s)" % describe(bb))
        for bb, (gg, cc, dd) in where.items():
            chosen[bb] = cc
            dist[bb] = dd
            load[gg] += 1
    short = np.nonzero(load < inp.cap)[0]
    if len(short):
        missing = int((inp.cap - load)[short].sum())
        raise CheckFailed("c", "%d input triangles are not among Blender's (beyond the %d it is expected to drop); first: %s" %
                          (missing, inp.soup_triangles - inp.expected, inp.cand[inp.cand_group == short[0]][0].tolist()))
    # a polygon: its n-2 triangles distinct, their vector areas adding up to its own
    for gg, (nrm, P) in inp.poly_groups.items():
        cs = sorted(chosen[np.nonzero(inp.cand_group[chosen] == gg)[0]].tolist())
        if len(set(cs)) != len(cs):
            raise CheckFailed("c", "a polygon drawn with the same triangle twice: %s" % P.tolist())
        area = sum(inp.cand_normal[k] for k in cs)
        scale = sum(np.linalg.norm(inp.cand_normal[k]) for k in cs)
        if np.linalg.norm(area - nrm) > 1e-6 * scale:
            raise CheckFailed("c", "a polygon's triangles do not cover it: %s" % P.tolist())
    return chosen, float(dist.max()) if nb else 0.0


def check(inp, bl, report, glb, tol_rel, want_mirrored):
    fig = report["figures"]
    info = {}
    # a stored mesh written as a part under its symmetries (report.json's symmetry_part) is one
    # datablock for the part, drawn by |K| objects per tile, and one for its fixed triangles
    parts = {m["id"]: m["symmetry_part"] for m in report["meshes"]
             if "symmetry_part" in m and m["symmetry_part"]["in_glb"] == "part"}  # scene.glb's own choice
    extra = sum(1 for p in parts.values() if p["fixed"])
    per_tile = {i: p["order"] + (1 if p["fixed"] else 0) for i, p in parts.items()}
    drawn = sum(per_tile.get(t["mesh"], 1) for t in report["tiles"])
    # ---- a. mesh datablocks = stored meshes
    n_db = len(bl.meshes)
    if not (n_db == fig["stored_meshes"] + extra == len(glb.get("meshes", []))):
        raise CheckFailed("a", "Blender made %d mesh datablocks; report.json says %d stored meshes (+ %d for fixed triangles), "
                          "scene.glb has %d meshes" % (n_db, fig["stored_meshes"], extra, len(glb.get("meshes", []))))
    # ---- b. mesh objects = drawn tiles (and the copies of the parts)
    n_ob = len(bl.objects)
    mesh_nodes = [nd["mesh"] for nd in glb.get("nodes", []) if "mesh" in nd]
    if not (n_ob == drawn == len(mesh_nodes)):
        raise CheckFailed("b", "Blender made %d mesh objects; report.json says %d tiles (%d shapes drawn), scene.glb has %d nodes "
                          "with a mesh" % (n_ob, fig["tiles"], drawn, len(mesh_nodes)))
    if inp.degenerate == 0 and not parts and inp.tiles != n_ob:
        raise CheckFailed("b", "the input has %d tiles (counted here), Blender %d mesh objects" % (inp.tiles, n_ob))
    if inp.degenerate == 0 and parts and inp.tiles != fig["tiles"]:
        raise CheckFailed("b", "the input has %d tiles (counted here), report.json %d" % (inp.tiles, fig["tiles"]))
    if inp.degenerate and inp.tiles > n_ob:
        raise CheckFailed("b", "the input's non-degenerate faces make %d tiles (counted here), Blender has %d mesh objects" % (inp.tiles, n_ob))
    # ---- a, continued: the instancing (objects per datablock)
    users = sorted(np.bincount([mi for _, mi, _ in bl.objects], minlength=n_db).tolist())
    glb_users = sorted(np.bincount(mesh_nodes, minlength=len(glb.get("meshes", []))).tolist())
    tiles_of = np.bincount([t["mesh"] for t in report["tiles"]], minlength=fig["stored_meshes"]).tolist()
    rep_users = sorted([n * parts[i]["order"] if i in parts else n for i, n in enumerate(tiles_of)] +
                       [n for i, n in enumerate(tiles_of) if i in parts and parts[i]["fixed"]])
    if not (users == glb_users == rep_users):
        raise CheckFailed("a", "objects per datablock %s, nodes per glTF mesh %s, tiles per stored mesh %s: not the same multiset" %
                          (users[-5:], glb_users[-5:], rep_users[-5:]))
    # ---- c. world triangles = the input's, less what Blender drops
    tol = inp.tolerance(tol_rel)
    B, obj, face, nrm = bl.world()
    nb = len(B)

    def describe(k):
        return "object %s face %d at %s" % (bl.objects[obj[k]][0], face[k], np.round(B[k], 6).tolist())

    if nb != inp.expected:
        raise CheckFailed("c", "Blender has %d world triangles, expected %d (%d in the soup, less %d with two equal welded corners "
                          "and %d repeating another's corners)" % (nb, inp.expected, inp.soup_triangles, inp.repeated_corner, inp.duplicates))
    b, g, c, d = match(inp, B, tol)
    chosen, worst = assign(inp, nb, b, g, c, d, describe)
    info["max_deviation"] = worst
    info["triangles"] = nb
    # ---- b, continued: every object on one tile, every tile drawn by one object
    tiles = inp.group_tile[inp.cand_group[chosen]]
    pairs = np.unique(np.stack([obj, tiles], axis=1)[tiles >= 0], axis=0)
    o_count = np.bincount(pairs[:, 0], minlength=n_ob)
    if (o_count > 1).any():
        oi = int(np.argmax(o_count > 1))
        raise CheckFailed("b", "object %s draws triangles of %d input tiles" % (bl.objects[oi][0], o_count[oi]))
    t_count = np.bincount(pairs[:, 1], minlength=inp.tiles)
    if not parts and (t_count > 1).any():
        raise CheckFailed("b", "%d input tiles are drawn by more than one object" % int((t_count > 1).sum()))
    if (t_count == 0).any():
        raise CheckFailed("b", "%d of the input's %d tiles are not drawn" % (int((t_count == 0).sum()), inp.tiles))
    # ---- d. mirrored objects: Blender's normals, by its normal matrix, face like the input's
    mirrored = [oi for oi, (_, _, M) in enumerate(bl.objects) if np.linalg.det(M[:3, :3]) < 0]
    if want_mirrored and not mirrored:
        raise CheckFailed("d", "no object with a negative-determinant world matrix")
    sel = np.isin(obj, mirrored)
    ref = inp.cand_normal[chosen[sel]]
    mine = nrm[sel]
    ok = np.linalg.norm(ref, axis=1) > 1e-12 * inp.diagonal ** 2
    dots = np.einsum("ij,ij->i", mine[ok], ref[ok])
    if (dots <= 0).any():
        k = np.nonzero(sel)[0][np.nonzero(ok)[0][np.nonzero(dots <= 0)[0][0]]]
        raise CheckFailed("d", "%d faces of mirrored objects face the other way than the input (first: %s)" % (int((dots <= 0).sum()), describe(k)))
    info["mirrored_objects"] = len(mirrored)
    info["mirrored_faces"] = int(sel.sum())
    info["tol"] = tol
    return info


def negative_controls(inp, bl, report, glb, tol_rel, want_mirrored):
    tol = inp.tolerance(tol_rel)
    cases = []
    # a: an extra datablock (one object's mesh copied)
    c = bl.copy()
    name, mi, M = c.objects[0]
    c.meshes.append(c.meshes[mi])
    c.objects[0] = (name, len(c.meshes) - 1, M)
    cases.append(("a", "an extra mesh datablock", c))
    # b: an extra object (a tile drawn twice)
    c = bl.copy()
    c.objects.append(c.objects[0])
    cases.append(("b", "an object drawn twice", c))
    # c: a face dropped, a face added twice, a face moved
    users = np.bincount([mi for _, mi, _ in bl.objects], minlength=len(bl.meshes))
    m1 = int(np.argmax(users == 1)) if (users == 1).any() else int(np.argmax(users))
    c = bl.copy()
    V, F, N = c.meshes[m1]
    c.meshes[m1] = (V, F[1:], N[1:])
    cases.append(("c", "a face dropped", c))
    c = bl.copy()
    c.meshes[m1] = (V, np.concatenate([F, F[:1][:, [1, 2, 0]]]), np.concatenate([N, N[:1]]))
    cases.append(("c", "a face twice", c))
    c = bl.copy()
    V2 = V.copy()
    V2[F[0, 0]] += 3 * tol  # 3 tol along each axis: 5.2 tol away
    c.meshes[m1] = (V2, F, N)
    cases.append(("c", "a vertex moved", c))
    c = bl.copy()
    c.meshes[m1] = (V, F[:, [0, 2, 1]], -N)
    cases.append(("c", "a mesh's faces reversed", c))
    c = bl.copy()
    F2 = F.copy()
    F2[1] = F2[0, [2, 0, 1]]
    c.meshes[m1] = (V, F2, N)
    cases.append(("c", "a face replaced by another's copy", c))
    # d: the normals of a mirrored object turned over (its triangles as they are)
    mir = [mi for _, mi, M in bl.objects if np.linalg.det(M[:3, :3]) < 0]
    if mir:
        c = bl.copy()
        k = next(k for k, (_, _, M) in enumerate(c.objects) if np.linalg.det(M[:3, :3]) < 0)
        name, mi, M = c.objects[k]
        c.objects[k] = (name, mi, M @ np.diag([1.0, 1.0, -1.0, 1.0]))
        cases.append(("c", "a mirrored object's mirror taken away", c))
        c = bl.copy()
        V, F, N = c.meshes[mir[0]]
        c.meshes[mir[0]] = (V, F, -N)
        cases.append(("d", "a mirrored object's normals turned over", c))
    elif want_mirrored:
        raise CheckFailed("d", "no mirrored object for the negative control")
    for want, what, c in cases:
        try:
            check(inp, c, report, glb, tol_rel, want_mirrored)
        except CheckFailed as e:
            if e.check != want:
                raise CheckFailed(want, "negative control '%s' failed check %s instead: %s" % (what, e.check, e))
            print("check_blender_import: negative control '%s': fails %s as it must (%s)" % (what, e.check, str(e)[:120]))
            continue
        raise CheckFailed(want, "negative control '%s' passed" % what)
    return len(cases)


def main():
    args = sys.argv[1:]
    tol_rel, want_mirrored, controls = 1e-6, False, False
    pos = []
    i = 0
    while i < len(args):
        if args[i] == "--tolerance":
            tol_rel = float(args[i + 1])
            i += 2
            continue
        if args[i] == "--mirrored":
            want_mirrored = True
        elif args[i] == "--negative-controls":
            controls = True
        else:
            pos.append(args[i])
        i += 1
    if len(pos) != 3 or not pos[2].endswith(".json"):
        sys.exit(__doc__.split("usage: ")[1])
    obj_path, outdir, bl_path = pos
    try:
        with open(outdir + "/report.json") as f:
            report = json.load(f)
        glb = read_glb_json(outdir + "/scene.glb")
        inp = Input(obj_path, report["options"]["weld_tolerance"])
        bl = Blender(bl_path)
        if inp.soup_triangles != report["input"]["triangles"]:
            raise CheckFailed("c", "%d triangles read here, report.json says %d" % (inp.soup_triangles, report["input"]["triangles"]))
        t0 = time.monotonic()
        info = check(inp, bl, report, glb, tol_rel, want_mirrored)
        t_check = time.monotonic() - t0
        n_controls = negative_controls(inp, bl, report, glb, tol_rel, want_mirrored) if controls else 0
    except CheckFailed as e:
        print("check_blender_import: FAIL: %s: %s" % (obj_path, e))
        sys.exit(1)
    print("check_blender_import: %s: Blender %s imported %d of the soup's %d triangles (expected %d: %d repeat another's welded "
          "corners in %d sets, %d have two equal welded corners); %d mesh datablocks = stored meshes, %d mesh objects = tiles "
          "(%d counted here), %d mirrored objects (%d faces) facing right; largest corner deviation %.3g (%.2g of the diagonal; "
          "tolerance %.3g); input %.1f s, check %.1f s, Blender's import %.1f s%s" %
          (obj_path, bl.info["blender"], info["triangles"], inp.soup_triangles, inp.expected, inp.duplicates, inp.duplicate_sets,
           inp.repeated_corner, len(bl.meshes), len(bl.objects), inp.tiles, info["mirrored_objects"], info["mirrored_faces"],
           info["max_deviation"], info["max_deviation"] / inp.diagonal, info["tol"], inp.seconds, t_check, bl.info["import_s"],
           ", %d negative controls failed as they must" % n_controls if controls else ""))


if __name__ == "__main__":
    main()
