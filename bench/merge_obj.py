#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Concatenates Wavefront OBJ scenes (v and f lines only) into one, each translated along x:
merge_obj.py OUT.obj IN1.obj DX1 [IN2.obj DX2 ...]. Used by bench/bench_agglomerative.sh to put
a generated scene and a field of standalone chairs side by side, apart (no contacts between
them), so that their repetition counts add up without new patterns spanning both."""
import sys


def main():
    out, args = sys.argv[1], sys.argv[2:]
    if not args or len(args) % 2:
        sys.exit("usage: merge_obj.py OUT.obj IN1.obj DX1 [IN2.obj DX2 ...]")
    lines, base = [], 0
    for path, dx in zip(args[0::2], args[1::2]):
        dx, n = float(dx), 0
        for line in open(path):
            if line.startswith("v "):
                x, y, z = (float(t) for t in line.split()[1:4])
                lines.append(f"v {x + dx!r} {y!r} {z!r}\n")
                n += 1
            elif line.startswith("f "):
                idx = [int(t.split("/")[0]) for t in line.split()[1:]]
                if min(idx) < 1:
                    sys.exit(f"merge_obj.py: {path}: relative indices are not supported")
                lines.append("f " + " ".join(str(i + base) for i in idx) + "\n")
        base += n
    tmp = out + ".tmp"
    with open(tmp, "w") as f:
        f.writelines(lines)
    import os
    os.replace(tmp, out)


if __name__ == "__main__":
    main()
