#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Checks the output of `tessera batch` independently of its C code (used by tests/test_batch.sh).

  check_batch.py summary OUTDIR INPUT=STATUS...   batch.json lists exactly these inputs (as given) in
      this order with these statuses; every record agrees with the files: the folder name is the
      documented encoding of the path, size and checksum are those of the file's bytes now (a second
      implementation of the checksum), the figures are those of the folder's report.json, ok and
      skipped inputs have all their outputs and a resume record, failed ones an error naming the
      input and no resume record; batch.csv has the same rows.
  check_batch.py same A B    two batches of the same inputs gave the same results: batch.json equal
      except times, memory, rank and jobs/ranks (ok and skipped count as the same), and every file
      of every output folder byte for byte (report.json and the resume record: except times and
      memory).
  check_batch.py direct BATCH ANALYZE   the one input of batch BATCH has the files `tessera analyze`
      wrote into ANALYZE, compared as above
  check_batch.py snapshot OUTDIR     prints name -> (mtime_ns, inode) of each folder's report.json
  check_batch.py changed S1 S2       prints the names whose report.json changed between snapshots
"""
import csv
import json
import os
import re
import struct
import sys

MASK = (1 << 64) - 1
FNV_OFFSET, FNV_PRIME = 0xCBF29CE484222325, 0x100000001B3
OUTPUTS = ["report.json", "scene.x3d", "flat.x3d", "scene.glb", "flat.glb"]
VOLATILE = {"timing_s", "wall_s", "peak_memory_bytes", "rank", "time_s"}  # time_s: hierarchy.json's stage time


def fail(msg):
    print("check_batch: FAIL: " + msg)
    sys.exit(1)


def checksum(data):
    """FNV-1a over little-endian 64-bit words in 4 lanes, the tail bytes, the length, an avalanche."""
    lanes = [(FNV_OFFSET + i) & MASK for i in range(4)]
    full = len(data) // 32 * 32
    for off in range(0, full, 32):
        words = struct.unpack_from("<4Q", data, off)
        for i in range(4):
            lanes[i] = ((lanes[i] ^ words[i]) * FNV_PRIME) & MASK
    x = FNV_OFFSET
    for lane in lanes:
        x = ((x ^ lane) * FNV_PRIME) & MASK
    for b in data[full:]:
        x = ((x ^ b) * FNV_PRIME) & MASK
    x = ((x ^ len(data)) * FNV_PRIME) & MASK
    x ^= x >> 33
    x = (x * 0xFF51AFD7ED558CCD) & MASK
    x ^= x >> 33
    x = (x * 0xC4CEB9FE1A85EC53) & MASK
    x ^= x >> 33
    return "fnv1a64x4:%016x" % x


def folder_name(path):
    keep = set(b"abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789._-")
    out = []
    for c in path.encode():
        out.append(chr(c) if c in keep else "+" if c == ord("/") else "%%%02X" % c)
    enc = "".join(out)
    if len(enc) <= 200:
        return enc
    return None  # long names carry a hash of the path: only their uniqueness is checked


def load(outdir):
    with open(os.path.join(outdir, "batch.json")) as f:
        return json.load(f)


def validate(doc, what, definition=None):
    """Validates against docs/schema/batch.schema.json when python3-jsonschema is installed."""
    try:
        import jsonschema
    except ImportError:
        return
    path = os.path.join(os.environ.get("TESSERA_SOURCE_DIR", "."), "docs", "schema", "batch.schema.json")
    with open(path) as f:
        schema = json.load(f)
    if definition:
        schema = {"$ref": "#/$defs/" + definition, "$defs": schema["$defs"]}
    errors = list(jsonschema.Draft202012Validator(schema).iter_errors(doc))
    if errors:
        fail("%s does not follow batch.schema.json: %s at %s" % (what, errors[0].message, list(errors[0].path)))


def summary(outdir, expect):
    b = load(outdir)
    validate(b, os.path.join(outdir, "batch.json"))
    if b.get("format") != "tessera.batch" or b.get("format_version") != 1:
        fail("batch.json: wrong format")
    recs = b["records"]
    got = [(r["input"], r["status"]) for r in recs]
    want = [tuple(e.rsplit("=", 1)) for e in expect]
    if got != want:
        fail("inputs and statuses %s, expected %s" % (got, want))
    counts = {s: sum(1 for r in recs if r["status"] == s) for s in ("ok", "skipped", "failed")}
    if b["inputs"] != len(recs) or any(b[s] != counts[s] for s in counts):
        fail("batch.json counts disagree with its records")
    names = [r["name"] for r in recs]
    if len(set(names)) != len(names):
        fail("two inputs share an output folder: %s" % names)
    for r in recs:
        if not os.path.isabs(r["path"]) or (os.path.exists(r["path"]) and os.path.realpath(r["path"]) != r["path"]):
            fail("%s: path is not canonical" % r["path"])
        expected_name = folder_name(r["path"])
        if expected_name is not None and r["name"] != expected_name:
            fail("%s: folder %s, expected %s" % (r["path"], r["name"], expected_name))
        folder = os.path.join(outdir, r["name"])
        if os.path.isfile(r["path"]):
            with open(r["path"], "rb") as f:
                data = f.read()
            if r["bytes"] != len(data):
                fail("%s: bytes %s, the file has %d" % (r["path"], r["bytes"], len(data)))
            if r["checksum"] != checksum(data):
                fail("%s: checksum %s, expected %s" % (r["path"], r["checksum"], checksum(data)))
        if r["status"] == "failed":
            if not r["error"] or r["path"] not in r["error"]:
                fail("%s: failed without an error naming it: %r" % (r["path"], r["error"]))
            if os.path.exists(os.path.join(folder, ".tessera-batch.json")):
                fail("%s: failed but has a resume record" % r["path"])
            continue
        if r["error"] is not None:
            fail("%s: %s with an error" % (r["path"], r["status"]))
        for f in OUTPUTS + [".tessera-batch.json"]:
            if not os.path.isfile(os.path.join(folder, f)):
                fail("%s: %s missing" % (folder, f))
        with open(os.path.join(folder, "report.json")) as f:
            rep = json.load(f)
        fig = rep["figures"]
        want = {"triangles": rep["input"]["triangles"], "tiles": fig["tiles"], "classes": fig["classes"],
                "stored_meshes": fig["stored_meshes"]}
        for k, v in want.items():
            if r[k] != v:
                fail("%s: %s %s, report.json says %s" % (r["path"], k, r[k], v))
        comp = {"triangles": fig["triangle_compression"], "x3d": fig["x3d"]["ratio"], "glb": fig["glb"]["ratio"]}
        for k, v in comp.items():
            if abs(r["compression"][k] - v) > 1e-12 * max(1.0, abs(v)):
                fail("%s: compression %s %s, report.json says %s" % (r["path"], k, r["compression"][k], v))
        if set(r["timing_s"]) != set(rep["timing_s"]):
            fail("%s: stage times %s, report.json has %s" % (r["path"], sorted(r["timing_s"]), sorted(rep["timing_s"])))
        if r["status"] == "ok" and any(abs(r["timing_s"][k] - rep["timing_s"][k]) > 1e-9 for k in rep["timing_s"]):
            fail("%s: stage times differ from report.json" % r["path"])
        if not (r["peak_memory_bytes"] > 1e6 and r["wall_s"] > 0):
            fail("%s: peak memory %s, wall %s" % (r["path"], r["peak_memory_bytes"], r["wall_s"]))
        with open(os.path.join(folder, ".tessera-batch.json")) as f:
            saved = json.load(f)
        validate(saved, os.path.join(folder, ".tessera-batch.json"), "resume_record")
        if saved["checksum"] != r["checksum"] or saved["bytes"] != r["bytes"] or saved["path"] != r["path"]:
            fail("%s: the resume record disagrees with batch.json" % r["path"])
        if saved["options"] != b["options"]:
            fail("%s: resume record options %s, batch options %s" % (r["path"], saved["options"], b["options"]))
    with open(os.path.join(outdir, "batch.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    if len(rows) != len(recs):
        fail("batch.csv has %d rows for %d records" % (len(rows), len(recs)))
    for row, r in zip(rows, recs):
        for k in ("input", "path", "name", "status", "triangles", "tiles", "classes"):
            v = "" if r[k] is None else str(r[k])
            if row[k] != v:
                fail("batch.csv %s of %s: %r, batch.json %r" % (k, r["path"], row[k], v))
        if r["status"] != "failed":
            for stage, t in r["timing_s"].items():
                if abs(float(row["time_" + stage]) - t) > 1e-12 * max(1, t):
                    fail("batch.csv time_%s of %s differs" % (stage, r["path"]))
    print("check_batch: %s: %d inputs (%d ok, %d skipped, %d failed) agree with their files" %
          (outdir, len(recs), counts["ok"], counts["skipped"], counts["failed"]))


def strip(x):
    if isinstance(x, dict):
        return {k: strip(v) for k, v in x.items() if k not in VOLATILE}
    if isinstance(x, list):
        return [strip(v) for v in x]
    if isinstance(x, str):
        # report.json's device names its thread count, which batch shares out per child and
        # which never changes a result (test_analyze checks 1 thread against all)
        return re.sub(r"\b\d+ threads\b", "N threads", x)
    return x


def normal_record(r):
    r = strip(r)
    if r.get("status") == "skipped":
        r["status"] = "ok"
    return r


def same_file(pa, pb, name):
    """One output file alike in both: report.html present (it embeds the stage times and the
    command line, whose -o differs; its data is checked by test_report), JSON equal except times
    and memory, every other file byte for byte."""
    f = os.path.basename(pa)
    if f == "report.html":
        if os.path.getsize(pa) == 0 or os.path.getsize(pb) == 0:
            fail("%s is empty" % name)
    elif f.endswith(".json"):
        with open(pa) as x, open(pb) as y:
            xa, yb = json.load(x), json.load(y)
        if f == ".tessera-batch.json":
            xa["record"], yb["record"] = normal_record(xa["record"]), normal_record(yb["record"])
        if strip(xa) != strip(yb):
            fail("%s differs beyond times and memory" % name)
    else:
        with open(pa, "rb") as x, open(pb, "rb") as y:
            if x.read() != y.read():
                fail("%s differs" % name)


def same_folder(fa, fb, name, ignore=()):
    la = sorted(f for f in (os.listdir(fa) if os.path.isdir(fa) else []) if f not in ignore)
    lb = sorted(f for f in (os.listdir(fb) if os.path.isdir(fb) else []) if f not in ignore)
    if la != lb:
        fail("%s: files %s vs %s" % (name, la, lb))
    for f in la:
        same_file(os.path.join(fa, f), os.path.join(fb, f), name + "/" + f)
    return len(la)


def direct(batch_dir, analyze_dir):
    """The one input of batch_dir was written as `tessera analyze` wrote analyze_dir: the same
    files (less batch's resume record), compared as by same_file."""
    recs = load(batch_dir)["records"]
    if len(recs) != 1 or recs[0]["status"] != "ok":
        fail("%s: expected one ok record, got %s" % (batch_dir, [(r["name"], r["status"]) for r in recs]))
    n = same_folder(os.path.join(batch_dir, recs[0]["name"]), analyze_dir, batch_dir, ignore=(".tessera-batch.json",))
    print("check_batch: %s: the %d files tessera analyze writes" % (batch_dir, n))


def same(a, b):
    ja, jb = load(a), load(b)
    top = lambda j: {k: v for k, v in j.items() if k not in ("records", "wall_s", "jobs", "ranks", "ok", "skipped")}
    if top(ja) != top(jb):
        fail("batch.json differs: %s vs %s" % (top(ja), top(jb)))
    ra = [normal_record(r) for r in ja["records"]]
    rb = [normal_record(r) for r in jb["records"]]
    if ra != rb:
        for x, y in zip(ra, rb):
            if x != y:
                fail("records differ:\n  %s\n  %s" % (x, y))
        fail("record counts differ")
    files = 0
    for r in ja["records"]:
        files += same_folder(os.path.join(a, r["name"]), os.path.join(b, r["name"]), r["name"])
    print("check_batch: %s and %s: the same %d records and %d output files" % (a, b, len(ra), files))


def snapshot(outdir):
    out = {}
    for r in load(outdir)["records"]:
        p = os.path.join(outdir, r["name"], "report.json")
        if os.path.exists(p):
            st = os.stat(p)
            out[r["name"]] = [st.st_mtime_ns, st.st_ino]
    print(json.dumps(out, sort_keys=True))


def changed(s1, s2):
    with open(s1) as f:
        a = json.load(f)
    with open(s2) as f:
        b = json.load(f)
    for k in sorted(set(a) | set(b)):
        if a.get(k) != b.get(k):
            print(k)


if __name__ == "__main__":
    cmd = sys.argv[1] if len(sys.argv) > 1 else ""
    if cmd == "summary":
        summary(sys.argv[2], sys.argv[3:])
    elif cmd == "same":
        same(sys.argv[2], sys.argv[3])
    elif cmd == "direct":
        direct(sys.argv[2], sys.argv[3])
    elif cmd == "snapshot":
        snapshot(sys.argv[2])
    elif cmd == "changed":
        changed(sys.argv[2], sys.argv[3])
    else:
        print(__doc__)
        sys.exit(2)
