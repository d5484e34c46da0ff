#!/usr/bin/env python3
"""Writes a glTF 2.0 scene of N nodes, each instancing one 12-triangle box with its own material:
the scene whose display lists are many times longer than the fenced blocks' pool.

usage: many_boxes_gltf.py OUT.gltf [N]
"""
import base64
import json
import math
import struct
import sys


def main():
    out = sys.argv[1]
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 5000
    # A unit box: 24 vertices (4 per face, flat normals), 36 indices.
    faces = [((1, 0, 0), (0, 1, 0)), ((-1, 0, 0), (0, 1, 0)), ((0, 1, 0), (0, 0, 1)),
             ((0, -1, 0), (0, 0, 1)), ((0, 0, 1), (0, 1, 0)), ((0, 0, -1), (0, 1, 0))]
    pos, nrm, idx = [], [], []
    for (nx, ny, nz), (ux, uy, uz) in faces:
        # v = n x u
        vx, vy, vz = ny * uz - nz * uy, nz * ux - nx * uz, nx * uy - ny * ux
        base = len(pos)
        for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            pos.append((0.5 * (nx + su * ux + sv * vx), 0.5 * (ny + su * uy + sv * vy), 0.5 * (nz + su * uz + sv * vz)))
            nrm.append((nx, ny, nz))
        a, b, c, d = base, base + 1, base + 2, base + 3
        # Counter-clockwise seen from outside.
        if (ux * (vy * nz - vz * ny) + uy * (vz * nx - vx * nz) + uz * (vx * ny - vy * nx)) > 0:
            idx += [a, b, c, a, c, d]
        else:
            idx += [a, c, b, a, d, c]
    blob = b"".join(struct.pack("<3f", *p) for p in pos) + b"".join(struct.pack("<3f", *v) for v in nrm) + \
        b"".join(struct.pack("<H", i) for i in idx)
    side = math.ceil(math.sqrt(n))
    materials = [{"name": f"m{i}", "pbrMetallicRoughness": {
        "baseColorFactor": [0.2 + 0.6 * (i % 7) / 7, 0.2 + 0.6 * (i % 5) / 5, 0.5, 1.0], "metallicFactor": 0.0,
        "roughnessFactor": 0.3 + 0.6 * (i % 3) / 3}} for i in range(n)]
    meshes = [{"name": f"box{i}", "primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2, "material": i}]}
              for i in range(n)]
    nodes = [{"name": f"n{i}", "mesh": i, "translation": [1.5 * (i % side - side / 2), 0.0, -1.5 * (i // side) - 3.0]}
             for i in range(n)]
    nodes.append({"name": "camera", "camera": 0, "translation": [0.0, side * 0.6, 4.0],
                  "rotation": [-0.2588190451, 0.0, 0.0, 0.9659258263]})
    doc = {
        "asset": {"version": "2.0", "generator": "cellframe tests/app/many_boxes_gltf.py"},
        "scene": 0,
        "scenes": [{"nodes": list(range(n + 1))}],
        "nodes": nodes,
        "cameras": [{"type": "perspective", "perspective": {"yfov": 1.0, "znear": 0.1, "zfar": 400.0}}],
        "meshes": meshes,
        "materials": materials,
        "buffers": [{"byteLength": len(blob), "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 288, "target": 34962},
            {"buffer": 0, "byteOffset": 288, "byteLength": 288, "target": 34962},
            {"buffer": 0, "byteOffset": 576, "byteLength": 72, "target": 34963},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 24, "type": "VEC3", "min": [-0.5, -0.5, -0.5], "max": [0.5, 0.5, 0.5]},
            {"bufferView": 1, "componentType": 5126, "count": 24, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5123, "count": 36, "type": "SCALAR"},
        ],
    }
    with open(out, "w") as f:
        json.dump(doc, f)


if __name__ == "__main__":
    main()
