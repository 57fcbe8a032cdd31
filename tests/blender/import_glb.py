# SPDX-License-Identifier: GPL-3.0-or-later
"""Imports a .glb with Blender's own glTF importer (io_scene_gltf2) and writes what Blender made of
it, for tests/check_blender_import.py (used by tests/test_blender_import.sh). Run as

    blender -b --factory-startup --python tests/blender/import_glb.py -- IN.glb OUT.json

OUT.json: Blender's version, the import time, the number of mesh datablocks and of mesh objects,
and per object its name, its mesh's name and its world matrix (Blender's matrix_world, row-major
4x4, in Blender's Z-up frame: the importer turns glTF's +Y up into +Z up). Beside it OUT.npz
(OUT.json with .npz for .json): per mesh datablock i, in bpy.data.meshes order, `v{i}` its
vertex positions (float32, as Blender stores them, in the object frame), `f{i}` its faces' vertex
indices in Blender's loop order (every face must be a triangle) and `n{i}` the face normals
Blender computes from that order. Nothing is transformed or reordered here; the checker does the
arithmetic. Exits non-zero (and Blender prints the traceback) when the import fails."""
import json
import sys
import time

import numpy

# Debian 12's Blender 3.4 importer still uses numpy.bool, an alias numpy 1.24 removed.
if "bool" not in vars(numpy):  # (hasattr would warn)
    numpy.bool = bool

import bpy  # noqa: E402  (after the shim, as the importer reads numpy.bool when it runs)


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    if len(argv) != 2 or not argv[1].endswith(".json"):
        sys.exit("usage: blender -b --factory-startup --python import_glb.py -- IN.glb OUT.json")
    glb, out_json = argv
    out_npz = out_json[:-len(".json")] + ".npz"

    # an empty scene: the factory startup file holds a cube, a camera and a light
    bpy.ops.wm.read_factory_settings(use_empty=True)
    if bpy.data.meshes or bpy.data.objects:
        sys.exit("import_glb: the empty scene is not empty")
    t0 = time.monotonic()
    result = bpy.ops.import_scene.gltf(filepath=glb)
    import_s = time.monotonic() - t0
    if "FINISHED" not in result:
        sys.exit("import_glb: import_scene.gltf returned %r" % (result,))
    bpy.context.view_layer.update()  # matrix_world of every object from its parents

    meshes = list(bpy.data.meshes)
    index = {m.name: i for i, m in enumerate(meshes)}
    arrays = {}
    for i, m in enumerate(meshes):
        nv, nf, nl = len(m.vertices), len(m.polygons), len(m.loops)
        v = numpy.empty(3 * nv, dtype=numpy.float32)
        m.vertices.foreach_get("co", v)
        totals = numpy.empty(nf, dtype=numpy.int32)
        m.polygons.foreach_get("loop_total", totals)
        starts = numpy.empty(nf, dtype=numpy.int32)
        m.polygons.foreach_get("loop_start", starts)
        loops = numpy.empty(nl, dtype=numpy.int32)
        m.loops.foreach_get("vertex_index", loops)
        if nf and (totals != 3).any():
            sys.exit("import_glb: mesh %r has faces that are not triangles" % m.name)
        f = loops[(starts[:, None] + numpy.arange(3)[None, :]).reshape(-1)] if nf else numpy.empty(0, numpy.int32)
        n = numpy.empty(3 * nf, dtype=numpy.float32)
        m.polygons.foreach_get("normal", n)
        arrays["v%d" % i] = v.reshape(-1, 3)
        arrays["f%d" % i] = f.reshape(-1, 3)
        arrays["n%d" % i] = n.reshape(-1, 3)

    objects = []
    for ob in bpy.data.objects:
        if ob.type != "MESH":
            continue
        objects.append({
            "name": ob.name,
            "mesh": ob.data.name,
            "mesh_index": index[ob.data.name],
            "matrix_world": [list(row) for row in ob.matrix_world],
        })
    numpy.savez(out_npz, **arrays)
    with open(out_json, "w") as out:
        json.dump({
            "blender": bpy.app.version_string,
            "glb": glb,
            "import_s": import_s,
            "mesh_datablocks": len(meshes),
            "mesh_names": [m.name for m in meshes],
            "mesh_objects": len(objects),
            "objects_all": len(bpy.data.objects),
            "objects": objects,
        }, out)
    print("import_glb: %s: %d mesh datablocks, %d mesh objects, %d faces, import %.1f s" %
          (glb, len(meshes), len(objects), sum(len(m.polygons) for m in meshes), import_s))


main()
