#!/usr/bin/env python3
"""Writes the seeds in corpus/fuzz_assimp/: a tetrahedron as ASCII FBX, COLLADA (placed by
two nodes), binary and ASCII STL, ASCII and binary PLY, and 3DS. Each seed is one byte
that picks the format (fuzz_assimp.cpp: 0 FBX, 1 COLLADA, 2 STL, 3 PLY, 4 3DS, modulo 5)
and the file. Writes the same bytes on every run: python3 tests/fuzz/make_assimp_seeds.py"""
import os, struct

here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus", "fuzz_assimp")
corners = [(1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)]
faces = [(1, 3, 2), (0, 2, 3), (0, 3, 1), (0, 1, 2)]


def fbx():
    vertices = ",".join("%g" % c for p in corners for c in p)
    # FBX ends each polygon with its last index as -(index + 1).
    polygons = ",".join("%d,%d,%d" % (a, b, -(c + 1)) for a, b, c in faces)
    return ("; FBX 7.4.0 project file\nFBXHeaderExtension:  {\n FBXHeaderVersion: 1003\n FBXVersion: 7400\n}\n"
            "GlobalSettings:  {\n Version: 1000\n}\nObjects:  {\n"
            ' Geometry: 1, "Geometry::tetra", "Mesh" {\n'
            "  Vertices: *%d {\n   a: %s\n  }\n  PolygonVertexIndex: *%d {\n   a: %s\n  }\n  GeometryVersion: 124\n }\n"
            ' Model: 2, "Model::tetra", "Mesh" {\n  Version: 232\n }\n}\n'
            'Connections:  {\n C: "OO",1,2\n C: "OO",2,0\n}\n'
            % (len(corners) * 3, vertices, len(faces) * 3, polygons)).encode()


def collada():
    positions = " ".join("%g" % c for p in corners for c in p)
    indices = " ".join("%d" % i for f in faces for i in f)
    nodes = "".join('<node id="n%d"><translate>%d 0 0</translate><instance_geometry url="#g"/></node>' % (n, 3 * n)
                    for n in range(2))
    return ('<?xml version="1.0"?><COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">'
            '<library_geometries><geometry id="g"><mesh><source id="p"><float_array id="pa" count="12">%s'
            '</float_array><technique_common><accessor source="#pa" count="4" stride="3"><param name="X" type="float"/>'
            '<param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common></source>'
            '<vertices id="v"><input semantic="POSITION" source="#p"/></vertices><triangles count="4">'
            '<input semantic="VERTEX" source="#v" offset="0"/><p>%s</p></triangles></mesh></geometry>'
            '</library_geometries><library_visual_scenes><visual_scene id="s">%s</visual_scene>'
            '</library_visual_scenes><scene><instance_visual_scene url="#s"/></scene></COLLADA>'
            % (positions, indices, nodes)).encode()


def stl_binary():
    out = b"spheremap fuzz seed".ljust(80, b" ") + struct.pack("<I", len(faces))
    for f in faces:
        out += struct.pack("<3f", 0, 0, 0) + b"".join(struct.pack("<3f", *corners[i]) for i in f) + b"\0\0"
    return out


def stl_ascii():
    lines = ["solid tetra"]
    for f in faces:
        lines += ["facet normal 0 0 0", "outer loop"] + ["vertex %g %g %g" % corners[i] for i in f] + ["endloop", "endfacet"]
    return ("\n".join(lines + ["endsolid tetra"]) + "\n").encode()


def ply(binary):
    header = ("ply\nformat %s 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
              "element face 4\nproperty list uchar int vertex_indices\nend_header\n"
              % ("binary_little_endian" if binary else "ascii")).encode()
    if binary:
        body = b"".join(struct.pack("<3f", *p) for p in corners) + b"".join(struct.pack("<B3i", 3, *f) for f in faces)
    else:
        body = ("".join("%g %g %g\n" % p for p in corners) + "".join("3 %d %d %d\n" % f for f in faces)).encode()
    return header + body


def chunk(kind, payload):
    return struct.pack("<HI", kind, 6 + len(payload)) + payload


def three_ds():
    vertices = struct.pack("<H", len(corners)) + b"".join(struct.pack("<3f", *p) for p in corners)
    facelist = struct.pack("<H", len(faces)) + b"".join(struct.pack("<4H", a, b, c, 0) for a, b, c in faces)
    mesh = chunk(0x4100, chunk(0x4110, vertices) + chunk(0x4120, facelist))
    return chunk(0x4D4D, chunk(0x0002, struct.pack("<I", 3)) + chunk(0x3D3D, chunk(0x4000, b"tetra\0" + mesh)))


seeds = {"tetra.fbx": (0, fbx()), "tetra.dae": (1, collada()), "tetra-binary.stl": (2, stl_binary()),
         "tetra-ascii.stl": (7, stl_ascii()), "tetra-ascii.ply": (3, ply(False)), "tetra-binary.ply": (8, ply(True)),
         "tetra.3ds": (4, three_ds())}
os.makedirs(here, exist_ok=True)
for name, (selector, data) in seeds.items():
    with open(os.path.join(here, name), "wb") as f:
        f.write(bytes([selector]) + data)
