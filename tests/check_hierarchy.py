#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Compares the hierarchy of `tessera hierarchy --with-tiles --json OUT` with the expectation
computed here from a generated scene's ground truth (tessera-gen scene --hierarchy:
OUT.hierarchy.json).

The expectation: the HAG of thesis ch. 9 built on the truth's units instead of tessera's
detected patterns. Its nodes are the scene and the truth's closed patterns (sigma = 2), each
being one unit of the construction hierarchy (chair_leg, table_leg, chair, object, ...); a
pattern's instances are the unit's instances (their tile sets from the truth). Groups and the
top level of the scene are not connected in the neighbourhood graph, so they are no patterns:
the levels compared are the scene, the objects (levels >= 2), the chairs and the tiles (the
table is not closed while every table holds chairs). Re-meshed tiles do not change the HAG in
either mode (mesh mode draws them through variants of the nodes); the compression is compared
on C(P) of the reference tiles, i.e. without the figures' `variant_cost`. The selection is the α-greedy of §9.3.2 as tessera documents it
(α = n_i - C_ref - C(child)/k before the child is picked, n_i - C_ref after, a child whose
chosen instances do not pay for it dropped), then Algorithm 7 (the first node of in-degree 1 in
reverse topological order removed, the nodes above recomputed, until none is left).

Compared: the nodes (as unit names: same set), each node's references per child (arc counts),
own tiles, levels and depth, mirrored arcs of chiral units, and the compression rate
(flat cost / C(scene), same C_ref). Prints the differences; exit 1 on any."""
import json
import sys


def main():
    out = json.load(open(sys.argv[1]))
    truth = json.load(open(sys.argv[2]))
    if truth.get("closed_patterns") is None:
        print(f"{sys.argv[2]}: the truth gives no closed patterns for this scene (pinwheel layout or contacts "
              "for a neighbour distance, docs/generator.md): nothing to compare", file=sys.stderr)
        return 2
    keep_single = "--keep-single" in sys.argv[3:]
    ref_cost = out["figures"]["ref_cost"]
    tri = [t["triangles"] for t in truth["tiles"]]
    units = {u["name"]: u for u in truth["units"]}
    bad = []

    # the truth's patterns as units
    pats = []
    for p in truth["closed_patterns"]:
        u = units.get(p["name"])
        if u is None or u["tiles_per_instance"] != p["tiles"] or len(u["instances"]) != p["instances"]:
            print(f"unsupported truth: closed pattern {p['name']} is not a unit (use scenes without near misses)")
            return 1
        pats.append(u)
    # tessera's node of each unit (by the reference's tile set) and its reference
    out_name = {}
    owner = {}
    for u in pats:
        for inst in u["instances"]:
            owner[frozenset(inst["tiles"])] = u["name"]
    for n in out["nodes"]:
        if n["pattern"] is None:
            out_name[n["id"]] = "scene"
            continue
        name = owner.get(frozenset(n["reference_tiles"]))
        if name is None:
            bad.append(f"tessera node {n['id']} (pattern {n['pattern']}, {n['tiles']} tiles) is no unit instance of the truth")
        out_name[n["id"]] = name
    out_ref = {out_name[n["id"]]: frozenset(n["reference_tiles"]) for n in out["nodes"] if out_name.get(n["id"])}

    class Node:
        pass

    nodes = []
    for u in sorted(pats, key=lambda u: (u["tiles_per_instance"], u["name"])):
        x = Node()
        x.name = u["name"]
        x.insts = [frozenset(i["tiles"]) for i in u["instances"]]
        x.mirrored = [i["mirrored"] for i in u["instances"]]
        x.chiral = all(
            (s[0] * (s[4] * s[8] - s[5] * s[7]) - s[1] * (s[3] * s[8] - s[5] * s[6]) + s[2] * (s[3] * s[7] - s[4] * s[6])) > 0
            for s in ([m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2]] for m in u["symmetry"]))
        ref = out_ref.get(x.name, x.insts[0])
        x.ref_index = x.insts.index(ref) if ref in x.insts else 0
        x.tiles = x.insts[x.ref_index]
        nodes.append(x)
    root = Node()
    root.name = "scene"
    root.tiles = frozenset(range(len(tri)))
    root.insts, root.mirrored, root.chiral, root.ref_index = [root.tiles], [False], True, 0
    nodes.append(root)
    for x in nodes:
        x.alive = True
        x.npoly = sum(tri[t] for t in x.tiles)

    def compute(xi):
        x = nodes[xi]
        cands = []
        for yi, y in enumerate(nodes):
            if not y.alive or len(y.tiles) >= len(x.tiles):
                continue
            seen = set()
            for r, s in enumerate(y.insts):
                if s <= x.tiles and s not in seen:
                    seen.add(s)
                    mirrored = y.mirrored[r] != y.mirrored[y.ref_index]
                    cands.append((len(y.tiles), yi, r, s, sum(tri[t] for t in s), mirrored))
        cands.sort(key=lambda c: (-c[0], c[1], c[2]))
        k = {}
        for c in cands:
            k[c[1]] = k.get(c[1], 0) + 1
        picked, gone, chosen = set(), set(), []
        while True:
            best, bi = None, None
            for i, c in enumerate(cands):
                if i in gone:
                    continue
                a = c[4] - ref_cost - (0 if c[1] in picked else nodes[c[1]].cost / k[c[1]])
                if best is None or a > best:
                    best, bi = a, i
            if best is None or not best > 0:
                break
            chosen.append(bi)
            picked.add(cands[bi][1])
            for i, c in enumerate(cands):
                if c[3] & cands[bi][3]:
                    gone.add(i)
        gain = {}
        for i in chosen:
            gain[cands[i][1]] = gain.get(cands[i][1], 0) + cands[i][4] - ref_cost
        chosen = [i for i in chosen if gain[cands[i][1]] > nodes[cands[i][1]].cost]
        x.arcs = [cands[i] for i in chosen]
        x.cost = x.npoly - sum(c[4] for c in x.arcs) + sum(nodes[y].cost for y in {c[1] for c in x.arcs}) + len(x.arcs) * ref_cost
        x.own = len(x.tiles) - sum(len(c[3]) for c in x.arcs)

    def reach():
        for x in nodes:
            x.indeg, x.reach = 0, False
        root.reach = True
        for x in reversed(nodes):
            if x.reach:
                for c in x.arcs:
                    nodes[c[1]].reach = True
                    nodes[c[1]].indeg += 1

    for i in range(len(nodes)):
        compute(i)
    reach()
    while not keep_single:
        v = next((i for i in range(len(nodes) - 1) if nodes[i].alive and nodes[i].reach and nodes[i].indeg == 1), None)
        if v is None:
            break
        nodes[v].alive = False
        nodes[v].arcs = []
        for i in range(v + 1, len(nodes)):
            if nodes[i].alive and len(nodes[i].tiles) > len(nodes[v].tiles):
                compute(i)
        reach()
    for x in nodes:
        x.level = 1 + max((nodes[c[1]].level for c in x.arcs), default=0)

    expect = {x.name: x for x in nodes if x.reach}
    got = {out_name.get(n["id"]): n for n in out["nodes"]}
    if set(expect) != set(got):
        bad.append(f"nodes: tessera {sorted(map(str, got))}, expected {sorted(expect)}")
    for name in sorted(set(expect) & set(got)):
        x, n = expect[name], got[name]
        want = {}
        want_m = {}
        for c in x.arcs:
            want[nodes[c[1]].name] = want.get(nodes[c[1]].name, 0) + 1
            want_m[nodes[c[1]].name] = want_m.get(nodes[c[1]].name, 0) + c[5]
        have, have_m = {}, {}
        for a in n["arcs"]:
            cn = out_name.get(a["child"])
            have[cn] = have.get(cn, 0) + 1
            have_m[cn] = have_m.get(cn, 0) + a["mirrored"]
        if want != have:
            bad.append(f"{name}: references {have}, expected {want}")
        for cn in want:
            if nodes[[y.name for y in nodes].index(cn)].chiral and want_m.get(cn, 0) != have_m.get(cn, 0):
                bad.append(f"{name}: mirrored references to {cn}: {have_m.get(cn, 0)}, expected {want_m[cn]}")
        if n["own"] != x.own:
            bad.append(f"{name}: {n['own']} own tiles, expected {x.own}")
        if n["level"] != x.level:
            bad.append(f"{name}: level {n['level']}, expected {x.level}")
    compression = len(tri) and sum(tri) / root.cost
    # C(P) of the reference tiles: the figures' cost less what the variants add (mesh mode)
    thesis_cost = out["figures"]["cost"] - out["figures"].get("variant_cost", 0)
    got_compression = thesis_cost > 0 and sum(tri) / thesis_cost
    if abs(got_compression - compression) > 1e-9 * compression:
        bad.append(f"compression {got_compression} (without the variants), expected {compression}")
    if out["figures"]["depth"] != root.level:
        bad.append(f"depth {out['figures']['depth']}, expected {root.level}")
    for b in bad:
        print(b)
    print(f"hierarchy: {len(got)} nodes, depth {out['figures']['depth']}, compression 1 : {out['figures']['compression']:.4f} "
          f"(expected {len(expect)} nodes, depth {root.level}, 1 : {compression:.4f}); {len(bad)} differences")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
