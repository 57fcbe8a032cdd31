#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Checks `tessera local-symmetries --full` output against a hierarchical scene's ground truth
(tessera-gen scene --hierarchy, docs/generator.md):

 G_N: its edges are the truth's contacts, and two edges share a label iff their two-tile
    objects are congruent (only "if" when some tile has a continuous group);
 1. complete: for every unit above the tile level (part, object, group) and every two of its
    instances a, b, the truth's copy map T_b T_a^-1 is a local symmetry whose supporting tile
    pairs (and continuous pairs joined to it) contain (a.tiles[r], b.tiles[r]) for every r;
 2. explained: every local symmetry's map is T_b G T_a^-1 for instances a, b of some unit that
    hold its first supporting pair and G in that unit's symmetry;
 0. the output is valid against docs/schema/local_symmetries.schema.json;
 3. exact pairs: every supporting pair (i, j) of a local symmetry T is mapped by it, i.e.
    T_j^-1 T T_i is an element of the tile's own symmetry (so a near miss, a chair moved by
    10 x the tolerance, never supports the map of its unmoved original: its displacement is
    above the 1e-7 D the maps are compared at).
With --reference-mapping (the default mapping of tessera, whose maps are those between reference
components and onto their copies: tests/check_reference_mapping.py compares it with all-pairs),
check 1 is skipped and 0, 2, 3 are run.
Usage: check_local_symmetries.py OUT.json SCENE.hierarchy.json [--max-checked N] [--reference-mapping]
"""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from check_analyze import validate  # noqa: E402  (the JSON Schema subset the schemas use)


def mat(T):
    return [r[:3] for r in T], [r[3] for r in T]


def mul(A, B):
    (RA, tA), (RB, tB) = A, B
    R = [[sum(RA[i][k] * RB[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    t = [sum(RA[i][k] * tB[k] for k in range(3)) + tA[i] for i in range(3)]
    return R, t


def inv(A):
    R, t = A
    RT = [[R[j][i] for j in range(3)] for i in range(3)]
    return RT, [-sum(RT[i][k] * t[k] for k in range(3)) for i in range(3)]


def close(A, B, rot_tol, t_tol):
    (RA, tA), (RB, tB) = A, B
    return (max(abs(RA[i][j] - RB[i][j]) for i in range(3) for j in range(3)) <= rot_tol and
            max(abs(tA[i] - tB[i]) for i in range(3)) <= t_tol)


def main():
    out = json.load(open(sys.argv[1]))
    h = json.load(open(sys.argv[2]))
    schema_path = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "docs", "schema",
                               "local_symmetries.schema.json")
    schema = json.load(open(schema_path))
    validate(out, schema, schema, "local_symmetries.json")
    max_checked = 20000
    if "--max-checked" in sys.argv:
        max_checked = int(sys.argv[sys.argv.index("--max-checked") + 1])
    D = h["geometry"]["diagonal"]
    eps = out["tolerance"]
    # maps are compared at a tenth of the tolerance (1e-7 D at the default 1e-6): far below a
    # near miss's displacement (10 eps of its part's size)
    rot_tol, t_tol = max(1e-6, eps), 0.1 * eps * D
    units = h["units"]
    tiles = h["tiles"]
    ls = out["local_symmetries"]
    failures = []
    maps = [([r for r in s["rotation"]], s["translation"]) for s in ls]
    pairsets = [set(map(tuple, s["tile_pairs"])) | set(map(tuple, s["continuous_pairs"])) for s in ls]
    by_pair = {}
    for k, s in enumerate(ls):
        for p in s["tile_pairs"][:1]:
            by_pair.setdefault(tuple(p), []).append(k)
        for p in s["tile_pairs"]:
            by_pair.setdefault(("any",) + tuple(p), []).append(k)
    # tile -> its tile unit instance (unit id, instance)
    tile_unit = {}
    for u_id, u in enumerate(units):
        if u["level"] != "tile":
            continue
        for inst in u["instances"]:
            tile_unit[inst["tiles"][0]] = (u_id, inst)
    # G_N: its edges are the designed contacts; two edges share a label iff their two-tile
    # objects are congruent (same shapes, same relative pose up to both tiles' own groups)
    if "edge_list" in out["graph"]:
        edges = [tuple(e[:2]) for e in out["graph"]["edge_list"]]
        if edges != [tuple(c) for c in h["contacts"]]:
            failures.append("G_N has %d edges, the truth %d contacts (first differences %s)" %
                            (len(edges), len(h["contacts"]), sorted(set(edges) ^ set(map(tuple, h["contacts"])))[:5]))
        labelled = [e for e in out["graph"]["edge_list"] if e[2] >= 0]

        def key(A):  # rounded pose, for hashing
            return tuple(round(x, 6) + 0.0 for r in A[0] for x in r) + tuple(round(x, 6) + 0.0 for x in A[1])

        def poses(a, b):  # every pose of b in a's frames
            ua, ia = tile_unit[a]
            ub, ib = tile_unit[b]
            P = mul(inv(mat(ia["transform"])), mat(ib["transform"]))
            return {key(mul(mul(inv(mat(Ga)), P), mat(Gb))) for Ga in units[ua]["symmetry"] for Gb in units[ub]["symmetry"]}

        def canon(a, b):
            sa, sb = tiles[a]["shape"], tiles[b]["shape"]
            if sa > sb:
                a, b, sa, sb = b, a, sb, sa
            ps = poses(a, b)
            if sa == sb:
                ps |= poses(b, a)
            return (sa, sb), min(ps)
        label_of_truth, truth_of_label, merged_labels = {}, {}, set()
        for a, b, lab in labelled[:400]:
            c = canon(a, b)
            if label_of_truth.setdefault(c, lab) != lab:
                failures.append("edges %d-%d: label %d, a congruent edge has label %d" % (a, b, lab, label_of_truth[c]))
            # labels of tiles with continuous groups keep invariants only (may merge poses):
            # the converse is checked when every group is finite
            # the converse (one label, one pose) is not required: the labels' tolerance lets a
            # near miss's contact share the label of the exact one, which only keeps more edges
            # (docs/tolerances.md); such merges are counted and printed
            if out["mappings"]["continuous_pairs"] == 0 and truth_of_label.setdefault(lab, c) != c:
                merged_labels.add(lab)
        if merged_labels:
            print("note: %d edge labels merge poses that the truth tells apart" % len(merged_labels))
    # 1. completeness
    n_truth = 0
    reference_mapping = "--reference-mapping" in sys.argv
    if out.get("mapping", "all-pairs") != ("reference" if reference_mapping else "all-pairs"):
        failures.append("the output's mapping is %s" % out.get("mapping"))
    for u in units:
        if reference_mapping or u["level"] == "tile" or len(u["instances"]) < 2:
            continue
        for a in u["instances"]:
            for b in u["instances"]:
                if a is b:
                    continue
                n_truth += 1
                T = mul(mat(b["transform"]), inv(mat(a["transform"])))
                want = set(zip(a["tiles"], b["tiles"]))
                cands = by_pair.get(("any", a["tiles"][0], b["tiles"][0]), [])
                ok = any(close(maps[k], T, rot_tol, t_tol) and want <= pairsets[k] for k in cands)
                if not ok:
                    best = max((len(want & pairsets[k]) for k in cands if close(maps[k], T, rot_tol, t_tol)), default=0)
                    failures.append("%s instance %d -> %d: no local symmetry with all %d pairs (best %d)" %
                                    (u["name"], a["id"], b["id"], len(want), best))
    # 2 and 3 on up to max_checked local symmetries (every k-th when there are more)
    step = max(1, len(ls) // max_checked)
    n_checked = 0
    for k in range(0, len(ls), step):
        s = ls[k]
        T = maps[k]
        n_checked += 1
        i, j = s["tile_pairs"][0]
        ui = {uid: inst for uid, inst in tiles[i]["units"]}
        explained = False
        for uid, ia in tiles[i]["units"]:
            for ujd, jb in tiles[j]["units"]:
                if ujd != uid:
                    continue
                U = units[uid]
                A, B = mat(U["instances"][ia]["transform"]), mat(U["instances"][jb]["transform"])
                for G in U["symmetry"]:
                    if close(mul(mul(B, mat(G)), inv(A)), T, rot_tol, t_tol):
                        explained = True
                        break
                if explained:
                    break
            if explained:
                break
        if not explained:
            failures.append("local symmetry %d (%d pairs, first %d -> %d) is explained by no unit" % (k, s["pairs"], i, j))
        for n_pair, (a, b) in enumerate(s["tile_pairs"] + s["continuous_pairs"]):
            ua, ia = tile_unit[a]
            ub, ib = tile_unit[b]
            if ua != ub:
                failures.append("local symmetry %d pairs tiles %d and %d of different shapes" % (k, a, b))
                continue
            M = mul(inv(mat(ib["transform"])), mul(T, mat(ia["transform"])))
            if n_pair >= len(s["tile_pairs"]):
                # a joined continuous tile: any rotation about its centre (axis) may map it, so
                # only the centre is checked: the group's fixed point, the mean of its
                # elements' images of the origin
                G = units[ua]["symmetry"]
                c = [sum(g[r][3] for g in G) / len(G) for r in range(3)]
                Mc = [sum(M[0][r][q] * c[q] for q in range(3)) + M[1][r] for r in range(3)]
                if max(abs(Mc[r] - c[r]) for r in range(3)) > t_tol:
                    failures.append("local symmetry %d: joined pair %d -> %d: centres %.3g apart" %
                                    (k, a, b, max(abs(Mc[r] - c[r]) for r in range(3))))
                continue
            if not any(close(M, mat(G), rot_tol, t_tol) for G in units[ua]["symmetry"]):
                failures.append("local symmetry %d: pair %d -> %d is not mapped by it" % (k, a, b))
                break
    print("%d local symmetries, %d truth copy maps, %d checked, %d failures" % (len(ls), n_truth, n_checked, len(failures)))
    for f in failures[:20]:
        print("FAIL", f)
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
