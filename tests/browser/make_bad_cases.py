#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Broken copies of one `analyze` output directory, for the negative cases of tests/test_render.sh:
each must make tests/browser/render.js fail, and for the reason the test names.

    make_bad_cases.py SRC_DIR WORK_DIR      creates WORK_DIR/<case>/ for each case below

  moved_gltf      every mesh node of scene.glb moved by a tenth of the scene's diagonal along x
  winding_gltf    every triangle of scene.glb's index buffers reversed and every material made
                  single-sided (the outside faces culled: the insides show)
  moved_x3d       every Transform of scene.x3d moved by a tenth of the diagonal along x
  blank_x3d       scene.x3d with an empty Scene
  truncated_glb   scene.glb cut to half its length
The flat files are left as they are. The diagonal is report.json's input diagonal.
"""
import json
import os
import re
import shutil
import struct
import sys

GLB_MAGIC, JSON_CHUNK, BIN_CHUNK = 0x46546C67, 0x4E4F534A, 0x004E4942


def read_glb(path):
    data = open(path, 'rb').read()
    magic, version, length = struct.unpack_from('<III', data, 0)
    if magic != GLB_MAGIC or version != 2 or length != len(data):
        sys.exit(f'make_bad_cases: {path}: not a glTF 2.0 binary file')
    pos, doc, binary = 12, None, None
    while pos < length:
        size, kind = struct.unpack_from('<II', data, pos)
        body = data[pos + 8:pos + 8 + size]
        if kind == JSON_CHUNK:
            doc = json.loads(body.decode('utf-8'))
        elif kind == BIN_CHUNK:
            binary = bytearray(body)
        pos += 8 + size
    return doc, binary


def write_glb(path, doc, binary):
    text = json.dumps(doc, separators=(',', ':')).encode('utf-8')
    text += b' ' * (-len(text) % 4)
    chunks = struct.pack('<II', len(text), JSON_CHUNK) + text
    if binary is not None:
        binary = bytes(binary) + b'\0' * (-len(binary) % 4)
        chunks += struct.pack('<II', len(binary), BIN_CHUNK) + binary
    with open(path, 'wb') as f:
        f.write(struct.pack('<III', GLB_MAGIC, 2, 12 + len(chunks)) + chunks)


def moved_gltf(d, shift):
    doc, binary = read_glb(os.path.join(d, 'scene.glb'))
    for node in doc.get('nodes', []):
        if 'mesh' in node:
            if 'matrix' in node:
                node['matrix'][12] += shift
            else:
                t = node.get('translation', [0.0, 0.0, 0.0])
                node['translation'] = [t[0] + shift, t[1], t[2]]
    write_glb(os.path.join(d, 'scene.glb'), doc, binary)


def winding_gltf(d):
    doc, binary = read_glb(os.path.join(d, 'scene.glb'))
    formats = {5121: 'B', 5123: 'H', 5125: 'I'}
    done = set()
    for mesh in doc['meshes']:
        for prim in mesh['primitives']:
            if 'indices' not in prim or prim['indices'] in done or prim.get('mode', 4) != 4:
                continue
            done.add(prim['indices'])
            acc = doc['accessors'][prim['indices']]
            view = doc['bufferViews'][acc['bufferView']]
            fmt = formats[acc['componentType']]
            size = struct.calcsize(fmt)
            base = view.get('byteOffset', 0) + acc.get('byteOffset', 0)
            for t in range(acc['count'] // 3):
                o = base + 3 * t * size
                a, b, c = struct.unpack_from('<3' + fmt, binary, o)
                struct.pack_into('<3' + fmt, binary, o, a, c, b)
    # a doubleSided material draws both sides and hides the winding: single-sided it shows
    for material in doc.get('materials', []):
        material['doubleSided'] = False
    write_glb(os.path.join(d, 'scene.glb'), doc, binary)


def moved_x3d(d, shift):
    p = os.path.join(d, 'scene.x3d')
    text = open(p, encoding='utf-8').read()
    moved, n = re.subn(r"(<Transform\b[^>]*?\btranslation=)(['\"])(\S+)",
                       lambda m: f'{m.group(1)}{m.group(2)}{float(m.group(3)) + shift:.9g}', text)
    if n == 0:
        sys.exit(f'make_bad_cases: {p}: no Transform translation to move')
    open(p, 'w', encoding='utf-8').write(moved)


def blank_x3d(d):
    p = os.path.join(d, 'scene.x3d')
    text = open(p, encoding='utf-8').read()
    blank, n = re.subn(r'(<Scene\b[^>]*>).*(</Scene>)', r'\1\2', text, flags=re.S)
    if n != 1:
        sys.exit(f'make_bad_cases: {p}: no Scene element')
    open(p, 'w', encoding='utf-8').write(blank)


def truncated_glb(d):
    p = os.path.join(d, 'scene.glb')
    data = open(p, 'rb').read()
    open(p, 'wb').write(data[:len(data) // 2])


def main():
    if len(sys.argv) != 3:
        sys.exit('usage: make_bad_cases.py SRC_DIR WORK_DIR')
    src, work = sys.argv[1:]
    shift = 0.1 * json.load(open(os.path.join(src, 'report.json')))['input']['diagonal']
    cases = {'moved_gltf': lambda d: moved_gltf(d, shift), 'winding_gltf': winding_gltf,
             'moved_x3d': lambda d: moved_x3d(d, shift), 'blank_x3d': blank_x3d, 'truncated_glb': truncated_glb}
    for name, make in cases.items():
        d = os.path.join(work, name)
        shutil.rmtree(d, ignore_errors=True)
        os.makedirs(d)
        for f in ('scene.glb', 'flat.glb', 'scene.x3d', 'flat.x3d', 'report.json'):
            shutil.copy(os.path.join(src, f), d)
        make(d)


if __name__ == '__main__':
    main()
