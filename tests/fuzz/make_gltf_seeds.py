#!/usr/bin/env python3
"""Writes the glTF seeds in corpus/fuzz_gltf/: a tetrahedron as .gltf (buffer in a data
URI, two nodes, one mirrored) and the same as .glb with a binary chunk. Run from anywhere:
python3 tests/fuzz/make_gltf_seeds.py"""
import base64, json, os, struct

here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus", "fuzz_gltf")
positions = struct.pack("<12f", 1, 1, 1, 1, -1, -1, -1, 1, -1, -1, -1, 1)
indices = struct.pack("<12H", 1, 3, 2, 0, 2, 3, 0, 3, 1, 0, 1, 2)
uvs = struct.pack("<8f", *[0.25] * 8)
buffer = positions + indices + uvs


def model(uri):
    b = {"byteLength": len(buffer)}
    if uri:
        b["uri"] = uri
    return {
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1]}],
        "nodes": [{"mesh": 0, "translation": [5, 0, 0]}, {"children": [2], "matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]},
                  {"mesh": 0, "scale": [-1, 1, 1], "rotation": [0, 0, 0, 1]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 2}, "indices": 1},
                                   {"attributes": {"POSITION": 0}, "mode": 1}]}],
        "buffers": [b],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48, "byteStride": 12},
                        {"buffer": 0, "byteOffset": 48, "byteLength": 24},
                        {"buffer": 0, "byteOffset": 72, "byteLength": 32}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3"},
                      {"bufferView": 1, "componentType": 5123, "count": 12, "type": "SCALAR"},
                      {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"}],
        "extras": {"note": "[{\"\\ brackets in a string"},
    }


os.makedirs(here, exist_ok=True)
with open(os.path.join(here, "tetrahedron.gltf"), "w") as f:
    json.dump(model("data:application/octet-stream;base64," + base64.b64encode(buffer).decode()), f)
text = json.dumps(model(None)).encode()
text += b" " * (-len(text) % 4)
glb = struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(text) + 8 + len(buffer))
glb += struct.pack("<II", len(text), 0x4E4F534A) + text + struct.pack("<II", len(buffer), 0x004E4942) + buffer
with open(os.path.join(here, "tetrahedron.glb"), "wb") as f:
    f.write(glb)
