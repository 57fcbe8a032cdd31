#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Checks that the reference mapping of `tessera local-symmetries` (the default, --mapping
reference) gives the clusters of the all-pairs mapping (--mapping all-pairs, thesis 8.3.5) up to
the equivalence documented in host/scene/local_symmetries.c. Both files written with --full.

Let S_c be the copy map of component c from the reference component R of its class, and R' the
class's second copy (reference_mapping.component_maps and .tiles of the reference run).
 1. every local symmetry of the reference mapping is a local symmetry of the all-pairs mapping:
    a map within the tolerance whose supporting pairs contain all of its own;
 2. every all-pairs local symmetry T, restricted to its pairs (i, j) from one component C onto
    one component C' (when there are at least sigma of them: the pairs of one instance pair that
    the patterns grow), is a reference-mapping local symmetry once conjugated into the
    references: U T S_C with U = S_C^-1 when C' = C, S_R' S_C'^-1 when C' is another copy of
    C's class, S_C'^-1 otherwise, whose pairs contain the images of all those pairs;
 3. every copy map S_c (c not a reference, R of 2 tiles or more) is a local symmetry whose pairs
    contain every (x, image of x), x in R.
Maps are compared on the tiles they carry (close()), not by their translations.
Two kinds are tolerated, and printed, because they are not instance pairs and mean shift's modes
depend on the points around them (found on the Conference scene, issue 10; all with sigma pairs):
 - pooled: a reference-mapping local symmetry none of whose (component, component) groups has
   sigma pairs (it reaches sigma only by pooling pairs of unrelated components; no pattern can
   use it, and all-pairs, which has more points around it, may put those pairs in other modes);
 - bridged: an all-pairs group of exactly sigma pairs whose cluster also holds a pair that the
   reference mapping does not map (a tile in a copy other than its class's reference and second
   copy): a third point between two points a bandwidth apart joins them in one mode, and the
   reference mapping, without that point, leaves them apart.
Everything else must match.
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

    pooled = []  # the two tolerated kinds (module docstring): printed, not failures

    def groups_of(pairs):
        g = {}
        for i, j in pairs:
            g.setdefault((comp[i], comp[j]), []).append((i, j))
        return g

    # 1.
    for k, s in enumerate(red["local_symmetries"]):
        if not found(fm, fs, fb, rmaps[k], set(map(tuple, s["tile_pairs"]))):
            what = "reference local symmetry %d (%d pairs, first %s) is no all-pairs local symmetry" % (
                k, len(rs[k]), s["tile_pairs"][0])
            if all(len(g) < sigma for g in groups_of(s["tile_pairs"]).values()):
                pooled.append(what + " (pooled: no two of its pairs join one component to one other)")
            else:
                failures.append(what)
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
                # a pair of the same mode that the reference mapping does not map: one of its
                # tiles is in a copy that is neither its class's reference nor the second copy
                unmapped = [(i, j) for i, j in s["tile_pairs"] if (comp[i], comp[j]) != (C, C2) and
                            any(ref[comp[x]] != comp[x] and second.get(ref[comp[x]]) != comp[x] for x in (i, j))]
                if len(pairs) == sigma and unmapped:
                    pooled.append("all-pairs local symmetry %d: its %d pairs from component %d onto %d have no "
                                  "counterpart (bridged: its mode also holds %d pairs the reference mapping does not map, first %s)" %
                                  (k, len(pairs), C, C2, len(unmapped), unmapped[0]))
                    continue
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
    print("reference mapping: %d vs %d local symmetries, %d component classes of %d components, %d all-pairs "
          "groups and %d copy maps checked, %d pooled or bridged (tolerated), %d failures" %
          (len(rs), len(fs), rm["component_classes"], rm["components"], n_groups, n_copies, len(pooled),
           len(failures)))
    for f in pooled[:20]:
        print("tolerated:", f)
    for f in failures[:20]:
        print("FAIL", f)
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
