#!/usr/bin/env python3
"""Writes the glTF test assets: assets/cubes.gltf + cubes.bin, assets/cubes.glb
and the matching assets/cube.obj.

Three unit cubes in a node hierarchy: a parent turned half about y and moved,
two children (one scaled, one turned half about x) and a grandchild. Every
number is a small binary fraction and every turn a half turn, so the node
matrices are exact in f32 and f64 alike and gltf-cubes-obj.toml (the same
scene from cube.obj and transform lists) is the same scene bit for bit.
Each cube face lists its corners in cube.obj's order and is split as the OBJ
loader splits a convex quad (the fan from its first corner), so both loaders
give the same triangles in the same order.

Run from the repository root: python3 scripts/make-gltf-assets.py
"""

import json
import struct

# Corner i of the unit cube about the origin: bit 0/1/2 = +x/+y/+z.
CORNERS = [
    [0.5 if i & 1 else -0.5, 0.5 if i & 2 else -0.5, 0.5 if i & 4 else -0.5]
    for i in range(8)
]
# Counter-clockwise from outside, 1-based as in the OBJ.
QUADS = [
    ([1, 3, 4, 2], [0, 0, -1]),
    ([5, 6, 8, 7], [0, 0, 1]),
    ([1, 2, 6, 5], [0, -1, 0]),
    ([3, 7, 8, 4], [0, 1, 0]),
    ([1, 5, 7, 3], [-1, 0, 0]),
    ([2, 4, 8, 6], [1, 0, 0]),
]


def cube_obj():
    lines = [
        "# cube.obj - the unit cube about the origin, written by",
        "# scripts/make-gltf-assets.py. No vn and no s: its normals come from the",
        "# crease angle, so every face is flat.",
    ]
    lines += ["v %g %g %g" % tuple(c) for c in CORNERS]
    lines += ["f " + " ".join(str(i) for i in q) for q, _ in QUADS]
    return "\n".join(lines) + "\n"


def buffer():
    positions, normals, indices = [], [], []
    for quad, normal in QUADS:
        base = len(positions)
        for i in quad:
            positions.append(CORNERS[i - 1])
            normals.append(normal)
        indices += [base, base + 1, base + 2, base, base + 2, base + 3]
    data = b"".join(struct.pack("<3f", *p) for p in positions)
    data += b"".join(struct.pack("<3f", *n) for n in normals)
    data += b"".join(struct.pack("<H", i) for i in indices)
    return data, len(positions), len(indices)


def document(byte_length, vertices, index_count, uri):
    vec3 = 12 * vertices
    buffer = {"byteLength": byte_length}
    if uri is not None:
        buffer["uri"] = uri
    return {
        "asset": {"version": "2.0", "generator": "trazo scripts/make-gltf-assets.py"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [
            {
                "name": "parent",
                "children": [1, 2],
                "translation": [0.25, 0.0, -0.5],
                "rotation": [0.0, 1.0, 0.0, 0.0],
            },
            {
                "name": "red child",
                "mesh": 0,
                "translation": [1.0, 0.0, 0.0],
                "scale": [1.0, 0.5, 1.0],
            },
            {
                "name": "blue child",
                "mesh": 1,
                "children": [3],
                "translation": [-1.0, 0.25, 0.0],
                "rotation": [1.0, 0.0, 0.0, 0.0],
            },
            {
                "name": "grey grandchild",
                "mesh": 2,
                "matrix": [0.5, 0, 0, 0, 0, 0.5, 0, 0, 0, 0, 0.5, 0, 0, -1.0, 0, 1],
            },
        ],
        "meshes": [
            {"name": "red cube", "primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2, "material": 0}]},
            {"name": "blue cube", "primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2, "material": 1}]},
            {"name": "plain cube", "primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2}]},
        ],
        "materials": [
            {
                "name": "red",
                "pbrMetallicRoughness": {
                    "baseColorFactor": [0.75, 0.25, 0.125, 1.0],
                    "metallicFactor": 0.0,
                    "roughnessFactor": 0.5,
                },
            },
            {
                "name": "blue",
                "pbrMetallicRoughness": {
                    "baseColorFactor": [0.125, 0.25, 0.75, 1.0],
                    "metallicFactor": 0.0,
                    "roughnessFactor": 0.25,
                },
            },
        ],
        "buffers": [buffer],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": vec3, "target": 34962},
            {"buffer": 0, "byteOffset": vec3, "byteLength": vec3, "target": 34962},
            {"buffer": 0, "byteOffset": 2 * vec3, "byteLength": 2 * index_count, "target": 34963},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": vertices, "type": "VEC3",
             "min": [-0.5, -0.5, -0.5], "max": [0.5, 0.5, 0.5]},
            {"bufferView": 1, "componentType": 5126, "count": vertices, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5123, "count": index_count, "type": "SCALAR"},
        ],
    }


def glb(doc, data):
    text = json.dumps(doc, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    data += b"\0" * (-len(data) % 4)
    chunks = struct.pack("<I4s", len(text), b"JSON") + text
    chunks += struct.pack("<I4s", len(data), b"BIN\0") + data
    return struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks


def main():
    data, vertices, index_count = buffer()
    with open("assets/cube.obj", "w") as f:
        f.write(cube_obj())
    with open("assets/cubes.bin", "wb") as f:
        f.write(data)
    with open("assets/cubes.gltf", "w") as f:
        json.dump(document(len(data), vertices, index_count, "cubes.bin"), f, indent=1)
        f.write("\n")
    with open("assets/cubes.glb", "wb") as f:
        f.write(glb(document(len(data), vertices, index_count, None), data))


if __name__ == "__main__":
    main()
