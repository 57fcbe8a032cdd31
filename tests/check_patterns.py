#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Compares the closed patterns of `tessera patterns --json` with the ground truth of a
hierarchical scene (tessera-gen scene --hierarchy: OUT.hierarchy.json, closed_patterns at
sigma = 2): the same patterns (a pattern is identified by its set of instances, each a tile
set), the same frequencies and tile counts. Prints the differences; exit 1 on any (precision
and recall must both be 100 %)."""
import json
import sys


def main():
    out = json.load(open(sys.argv[1]))
    truth = json.load(open(sys.argv[2]))
    if truth.get("closed_patterns") is None:
        print(f"{sys.argv[2]}: the truth gives no closed patterns for this scene (pinwheel layout or contacts "
              "for a neighbour distance, docs/generator.md): nothing to compare", file=sys.stderr)
        return 2
    got = [p for p in out["patterns"] if p["closed"]]
    owner = {}
    for p in got:
        for inst in p["instances"]:
            owner.setdefault(frozenset(inst), p["id"])
    matched = set()
    bad = 0
    for p in truth["closed_patterns"]:
        g = owner.get(frozenset(p["reference_tiles"]))
        if g is None:
            print(f"missing: truth pattern {p['id']} {p['name']} ({p['tiles']} tiles, frequency {p['frequency']}, "
                  f"{p['instances']} instances, reference {sorted(p['reference_tiles'])[:12]})")
            bad += 1
            continue
        q = next(x for x in got if x["id"] == g)
        matched.add(g)
        if (q["frequency"], q["tiles"], len(q["instances"])) != (p["frequency"], p["tiles"], p["instances"]):
            print(f"wrong: {p['name']}: frequency {q['frequency']} (truth {p['frequency']}), tiles {q['tiles']} "
                  f"(truth {p['tiles']}), instances {len(q['instances'])} (truth {p['instances']})")
            bad += 1
    for q in got:
        if q["id"] not in matched:
            print(f"extra: pattern {q['id']} ({q['tiles']} tiles, frequency {q['frequency']}, "
                  f"{len(q['instances'])} instances, reference {sorted(q['instances'][0])[:12]})")
            bad += 1
    print(f"closed patterns: {len(got)} found, {len(truth['closed_patterns'])} in the truth, {bad} differences")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
