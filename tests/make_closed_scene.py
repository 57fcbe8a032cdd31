#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""A closed room for test_report: one hull tile (a box of W x H x D, its faces turned inwards)
around a grid of tables (copies of one box, some rotated about the vertical, one at the centre).
From outside only the hull is seen; report.html must start cut and show the tables.
    make_closed_scene.py OUT.obj SEED"""
import math
import random
import sys


def box(lo, hi, inward=False):
    """12 triangles over 8 shared corners (one edge-connected tile)."""
    x0, y0, z0 = lo
    x1, y1, z1 = hi
    v = [(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0), (x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)]
    quads = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (3, 7, 6, 2), (0, 4, 7, 3), (1, 2, 6, 5)]
    f = []
    for a, b, c, d in quads:
        f += [(a, c, b), (a, d, c)] if inward else [(a, b, c), (a, c, d)]
    return v, f


def main():
    out, seed = sys.argv[1], int(sys.argv[2])
    rng = random.Random(seed)
    verts, faces = [], []

    def add(v, f, yaw=0.0, at=(0.0, 0.0, 0.0)):
        c, s, base = math.cos(yaw), math.sin(yaw), len(verts)
        for x, y, z in v:
            verts.append((c * x + s * z + at[0], y + at[1], -s * x + c * z + at[2]))
        faces.extend(tuple(base + i for i in t) for t in f)

    add(*box((-10, 0, -10), (10, 5, 10), inward=True))  # the room
    table = box((-0.75, 0, -0.5), (0.75, 1.2, 0.5))
    for i in (-1, 0, 1):
        for j in (-1, 0, 1):
            add(*table, yaw=rng.uniform(0, math.pi), at=(5.0 * i + rng.uniform(-0.5, 0.5) * (i != 0 or j != 0), 0.01,
                                                         5.0 * j + rng.uniform(-0.5, 0.5) * (i != 0 or j != 0)))
    with open(out, "w") as fp:
        fp.write("# a closed room with tables (tests/make_closed_scene.py, seed %d)\n" % seed)
        for x, y, z in verts:
            fp.write("v %.9g %.9g %.9g\n" % (x, y, z))
        for a, b, c in faces:
            fp.write("f %d %d %d\n" % (a + 1, b + 1, c + 1))


if __name__ == "__main__":
    main()
