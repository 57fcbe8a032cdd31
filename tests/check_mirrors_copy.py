#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""`analyze --mirrors copy` against `--mirrors instance` of the same input (tests/test_mirrors_copy.sh).
Read from the written files, not from tessera's own flags where a file says it:
  * no transform of scene.x3d or scene.glb has a negative determinant (every node's and every
    Transform's own matrix, so every composed one too), and report.json says mirrors = copy and
    mirrored_instances = 0;
  * the count: mirrored_copies equals the instance run's mirrored_instances, and
    mirror_twin_meshes equals the instance run's stored meshes that have a mirrored instance;
  * sharing: the tiles that were mirrored instances of one stored mesh are instances of one
    stored mesh in the copy run, a mesh that no proper tile uses; the proper tiles keep theirs;
  * stored meshes: the instance run's, plus the twins, less the meshes all of whose instances
    were mirrored (a stored mesh is kept only while some tile uses it).
(Both outputs were matched triangle for triangle against the input by check_analyze.py.)
usage: check_mirrors_copy.py INSTANCE_OUTDIR COPY_OUTDIR"""
import json
import os
import struct
import sys
import xml.etree.ElementTree as ET


def fail(msg):
    print("check_mirrors_copy: FAIL: " + msg)
    sys.exit(1)


def det3(M):
    return (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
            M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]))


def glb_dets(path):
    data = open(path, "rb").read()
    jlen, = struct.unpack_from("<I", data, 12)
    doc = json.loads(data[20:20 + jlen])
    dets = []
    for n in doc.get("nodes", []):
        if "matrix" in n:
            m = n["matrix"]
            dets.append(det3([[m[0], m[4], m[8]], [m[1], m[5], m[9]], [m[2], m[6], m[10]]]))
        elif "scale" in n:
            s = n["scale"]
            dets.append(s[0] * s[1] * s[2])
        else:
            dets.append(1.0)
    ext = doc.get("extensionsUsed", [])
    if "EXT_mesh_gpu_instancing" in ext:
        fail(path + ": EXT_mesh_gpu_instancing is not checked here")
    return dets


def x3d_dets(path):
    dets = []
    for tr in ET.parse(path).getroot().iter("Transform"):
        s = [float(v) for v in tr.get("scale", "1 1 1").split()]
        dets.append(s[0] * s[1] * s[2])  # the rotation is proper; the scale says the handedness
    return dets


def main():
    inst_dir, copy_dir = sys.argv[1], sys.argv[2]
    ri = json.load(open(os.path.join(inst_dir, "report.json")))
    rc = json.load(open(os.path.join(copy_dir, "report.json")))
    fi, fc = ri["figures"], rc["figures"]
    for name, dets in (("scene.glb", glb_dets(os.path.join(copy_dir, "scene.glb"))),
                       ("scene.x3d", x3d_dets(os.path.join(copy_dir, "scene.x3d")))):
        neg = sum(1 for d in dets if d < 0)
        if neg:
            fail("%s: %d of %d transforms have a negative determinant" % (name, neg, len(dets)))
    neg_inst = sum(1 for d in glb_dets(os.path.join(inst_dir, "scene.glb")) if d < 0)
    if fi["mirrored_instances"] and not neg_inst:
        fail("the instance run's scene.glb has no mirrored node: the comparison proves nothing")
    if rc["options"]["mirrors"] != "copy" or ri["options"]["mirrors"] != "instance":
        fail("options.mirrors: %s and %s" % (ri["options"]["mirrors"], rc["options"]["mirrors"]))
    if fc["mirrored_instances"] != 0:
        fail("copy run: %d mirrored instances" % fc["mirrored_instances"])
    if fc["mirrored_copies"] != fi["mirrored_instances"]:
        fail("mirrored_copies %d, the instance run has %d mirrored instances" % (fc["mirrored_copies"], fi["mirrored_instances"]))
    ti, tc = ri["tiles"], rc["tiles"]
    if len(ti) != len(tc):
        fail("tile counts differ")
    mirrored_of = {}  # instance-run mesh -> its mirrored tiles
    for k, t in enumerate(ti):
        if t["mirrored"]:
            mirrored_of.setdefault(t["mesh"], []).append(k)
    if fc["mirror_twin_meshes"] != len(mirrored_of):
        fail("mirror_twin_meshes %d, %d stored meshes have mirrored instances" % (fc["mirror_twin_meshes"], len(mirrored_of)))
    proper_meshes = {tc[k]["mesh"] for k, t in enumerate(ti) if not t["mirrored"]}
    twins = set()
    for mesh, ks in mirrored_of.items():
        got = {tc[k]["mesh"] for k in ks}
        if len(got) != 1:
            fail("the mirrored instances of mesh %d are drawn from %d meshes, not one twin" % (mesh, len(got)))
        twin = got.pop()
        if twin in proper_meshes or twin in twins:
            fail("the twin of mesh %d (mesh %d) is shared with other tiles" % (mesh, twin))
        twins.add(twin)
        if any(tc[k]["mirrored"] for k in ks):
            fail("a copied tile is still flagged mirrored")
    # proper tiles: same mesh partition as before
    pairs = {}
    for k, t in enumerate(ti):
        if not t["mirrored"]:
            if pairs.setdefault(t["mesh"], tc[k]["mesh"]) != tc[k]["mesh"]:
                fail("the proper instances of mesh %d were split" % t["mesh"])
    used_proper = {t["mesh"] for t in ti if not t["mirrored"]}
    all_mirrored = len(set(mirrored_of) - used_proper)
    want = fi["stored_meshes"] + len(mirrored_of) - all_mirrored
    if fc["stored_meshes"] != want:
        fail("copy run stores %d meshes, expected %d + %d twins - %d left unused" %
             (fc["stored_meshes"], fi["stored_meshes"], len(mirrored_of), all_mirrored))
    print("check_mirrors_copy: ok: %d mirrored instances copied onto %d twins; meshes %d -> %d, stored triangles %d -> %d"
          % (fc["mirrored_copies"], fc["mirror_twin_meshes"], fi["stored_meshes"], fc["stored_meshes"],
             fi["stored_triangles"], fc["stored_triangles"]))


if __name__ == "__main__":
    main()
