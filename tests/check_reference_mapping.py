#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Checks that the reference mapping of `tessera local-symmetries` (the default, --mapping
reference) gives the clusters of the all-pairs mapping (--mapping all-pairs, thesis 8.3.5) up to
the equivalence documented in host/local/local_symmetries.c. Both files written with --full.

Let S_c be the copy map of component c from the reference component R of its class, and R' the
class's second copy (reference_mapping.component_maps and .tiles of the reference run). A local
symmetry's pairs (i, j) fall in groups by the components (C, C') of i and j; a group of at least
sigma pairs carries tiles of C onto tiles of C' (an instance pair of the patterns), and the groups
are what is compared, both ways:
 1. every group of a reference-mapping local symmetry is, with the same map, inside an all-pairs
    local symmetry (its pairs among the other's);
 2. every group of an all-pairs local symmetry is a reference-mapping one once conjugated into the
    references: U T S_C with U = S_C^-1 when C' = C, S_R' S_C'^-1 when C' is another copy of C's
    class, S_C'^-1 otherwise, whose pairs contain the images of all the group's pairs;
 3. every copy map S_c (c not a reference, R of 2 tiles or more) is a local symmetry whose pairs
    contain every (x, image of x), x in R.
Groups of fewer than sigma pairs are not compared, either way: a cluster made only of such groups
(one tile of each of several unrelated objects carried onto another) holds, in the reference
mapping, only the pairs between the references it maps, so it is a piece of an all-pairs cluster
at best. Such clusters are counted (and how many of the reference mapping's lie whole inside an
all-pairs one), not asserted. Nothing else is tolerated: any difference is a failure.
Maps are compared on the tiles they carry (close()), not by their translations.
Usage: check_reference_mapping.py ALL.json REFERENCE.json
"""
import json
import sys


def mul(A, B):
    (RA, tA), (RB, tB) = A, B
    R = [[sum(RA[i][k] * RB[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    t = [sum(RA[i][k] * tB[k] for k in range(3)) + tA[i] for i in range(3)]
    return R, t


def inv(A):
    R, t = A
    RT = [[R[j][i] for j in range(3)] for i in range(3)]
    return RT, [-sum(RT[i][k] * t[k] for k in range(3)) for i in range(3)]


def apply(A, p):
    R, t = A
    return [sum(R[i][k] * p[k] for k in range(3)) + t[i] for i in range(3)]


def det(R):
    return (R[0][0] * (R[1][1] * R[2][2] - R[1][2] * R[2][1]) - R[0][1] * (R[1][0] * R[2][2] - R[1][2] * R[2][0]) +
            R[0][2] * (R[1][0] * R[2][1] - R[1][1] * R[2][0]))


def close(A, B, pairs, tiles):
    """A and B are the same local symmetry on the tile pairs: the same determinant, rotations
    within 1e-3 (two maps of one pair that differ by a tile's own symmetry differ by far more)
    and A, B carry every p_i of the pairs to within tau_i + tau_j of each other. Translations
    are not compared directly: in input coordinates a rotation error of 1e-6 moves them by
    1e-6 times the distance from the origin (ε D on Conference, while both maps carry every
    tile within its τ)."""
    (RA, tA), (RB, tB) = A, B
    if (det(RA) > 0) != (det(RB) > 0):
        return False
    if max(abs(RA[i][j] - RB[i][j]) for i in range(3) for j in range(3)) > 1e-3:
        return False
    for i, j in pairs:
        a, b = apply(A, tiles[i][:3]), apply(B, tiles[i][:3])
        if sum((a[d] - b[d]) ** 2 for d in range(3)) ** 0.5 > tiles[i][3] + tiles[j][3]:
            return False
    return True


def main():
    full, red = (json.load(open(p)) for p in sys.argv[1:3])
    assert full["mapping"] == "all-pairs" and red["mapping"] == "reference", "give ALL.json then REFERENCE.json"
    sigma = red["sigma"]
    tiles = red["graph"]["tile_centroids"]
    rm = red["reference_mapping"]
    comp = [c for c, _ in rm["tiles"]]
    corr = [x for _, x in rm["tiles"]]
    ref = [int(m[0]) for m in rm["component_maps"]]
    S = [([m[1:4], m[4:7], m[7:10]], m[10:13]) for m in rm["component_maps"]]
    second = {}
    for c, r in enumerate(ref):
        if r != c and r not in second:
            second[r] = c
    image_in = {}  # (component, reference tile) -> its tile in that component
    for t, (c, x) in enumerate(rm["tiles"]):
        image_in[(c, x)] = t

    def index(ls):
        maps = [(s["rotation"], s["translation"]) for s in ls]
        # a tile with a continuous group joins a local symmetry as a continuous pair
        sets = [set(map(tuple, s["tile_pairs"])) | set(map(tuple, s["continuous_pairs"])) for s in ls]
        by_pair = {}
        for k in range(len(ls)):
            for p in sets[k]:
                by_pair.setdefault(p, []).append(k)
        return maps, sets, by_pair

    fm, fs, fb = index(full["local_symmetries"])
    rmaps, rs, rb = index(red["local_symmetries"])
    failures = []

    def found(maps, sets, by_pair, T, want):
        first = min(want)
        return any(want <= sets[k] and close(maps[k], T, want, tiles) for k in by_pair.get(first, []))

    def groups_of(pairs):
        g = {}
        for i, j in pairs:
            g.setdefault((comp[i], comp[j]), []).append((i, j))
        return g

    # 1.
    n_ref_groups = 0
    pooled, pooled_inside = 0, 0  # reference clusters of small groups only: counted, not asserted
    for k, s in enumerate(red["local_symmetries"]):
        if all(len(g) < sigma for g in groups_of(s["tile_pairs"]).values()):
            pooled += 1
            pooled_inside += found(fm, fs, fb, rmaps[k], set(map(tuple, s["tile_pairs"])))
        for (C, C2), pairs in sorted(groups_of(s["tile_pairs"]).items()):
            if len(pairs) < sigma:
                continue
            n_ref_groups += 1
            if not found(fm, fs, fb, rmaps[k], set(pairs)):
                failures.append("reference local symmetry %d: its %d pairs from component %d onto %d (first %s) "
                                "are in no all-pairs local symmetry" % (k, len(pairs), C, C2, pairs[0]))
    # 2.
    n_groups = 0
    for k, s in enumerate(full["local_symmetries"]):
        groups = {}
        for i, j in s["tile_pairs"]:
            groups.setdefault((comp[i], comp[j]), []).append((i, j))
        for (C, C2), pairs in sorted(groups.items()):
            if len(pairs) < sigma:
                continue
            n_groups += 1
            a, b = ref[C], ref[C2]
            if C == C2:
                U, place = inv(S[C]), (lambda j: corr[j])
            elif a == b:
                R2 = second[a]
                U, place = mul(S[R2], inv(S[C2])), (lambda j, R2=R2: image_in[(R2, corr[j])])
            else:
                U, place = inv(S[C2]), (lambda j: corr[j])
            T = mul(mul(U, fm[k]), S[C])
            want = {(corr[i], place(j)) for i, j in pairs}
            if not found(rmaps, rs, rb, T, want):
                failures.append("all-pairs local symmetry %d: its %d pairs from component %d onto %d (first %s) "
                                "have no counterpart %s" % (k, len(pairs), C, C2, pairs[0], sorted(want)[:3]))
    # 3.
    n_copies = 0
    for c, r in enumerate(ref):
        if r == c:
            continue
        members = [x for x in range(len(comp)) if comp[x] == r]
        if len(members) < 2:
            continue
        n_copies += 1
        want = {(x, image_in[(c, x)]) for x in members}
        if not found(rmaps, rs, rb, S[c], want):
            failures.append("copy map of component %d (reference %d) is not a local symmetry with all its pairs" % (c, r))
    print("reference mapping: %d vs %d local symmetries, %d component classes of %d components, %d reference "
          "groups, %d all-pairs groups and %d copy maps checked, %d failures" %
          (len(rs), len(fs), rm["component_classes"], rm["components"], n_ref_groups, n_groups, n_copies,
           len(failures)))
    print("not compared: %d reference local symmetries of groups of fewer than %d pairs only, %d of them whole "
          "inside an all-pairs one" % (pooled, sigma, pooled_inside))
    for f in failures[:20]:
        print("FAIL", f)
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
