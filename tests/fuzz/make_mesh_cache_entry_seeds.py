#!/usr/bin/env python3
"""Writes the seeds in corpus/fuzz_mesh_cache_entry/: mesh-cache entries laid out as
app/cache/mesh_cache.cpp writes them (magic "SMMESH02", key length, key, vertex count, index
count, flags, XXH3-64 checksum of the vertex then index bytes, then the vertices as 8 floats
each and the indices as 32-bit words, little-endian): a good closed tetrahedron, an open
triangle with an empty key, and damaged ones (counts claiming 2^40 vertices over a few
bytes, a wrong checksum, a truncated entry, an index past the vertices with a matching
checksum, a NaN position). Run from anywhere: python3 tests/fuzz/make_mesh_cache_entry_seeds.py (needs python3-xxhash)"""
import os, struct

import xxhash

here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus", "fuzz_mesh_cache_entry")


def xxh3(data):  # app/cache/content_hash.hpp's contentHash
    return xxhash.xxh3_64_intdigest(data)


def entry(key, vertices, indices, closed, checksum=None, counts=None):
    key = key.encode()
    arrays = b"".join(struct.pack("<8f", *v) for v in vertices) + struct.pack("<%dI" % len(indices), *indices)
    checksum = xxh3(arrays) if checksum is None else checksum
    vertex_count, index_count = counts or (len(vertices), len(indices))
    return (b"SMMESH02" + struct.pack("<I", len(key)) + key +
            struct.pack("<QQQQ", vertex_count, index_count, 1 if closed else 0, checksum) + arrays)


# position, normal, uv
tetra = [(0, 0, 0, -0.577, -0.577, -0.577, 0, 0), (1, 0, 0, 1, 0, 0, 1, 0),
         (0, 1, 0, 0, 1, 0, 0, 1), (0, 0, 1, 0, 0, 1, 1, 1)]
faces = [0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3]
key = "mesh-loader-1|/srv/models/tetra.obj|96|0123456789abcdef"
good = entry(key, tetra, faces, True)
seeds = {
    "good-tetra.mesh": good,
    "empty-key-triangle.mesh": entry("", tetra[:3], [0, 1, 2], False),
    "claims-2-40-vertices.mesh": entry("k", tetra, faces, True, counts=(1 << 40, 12)),
    "bad-checksum.mesh": entry(key, tetra, faces, True, checksum=xxh3(b"x")),
    "truncated.mesh": good[:-5],
    "index-past-the-vertices.mesh": entry("k", tetra, faces[:-1] + [4], True),
    "nan-position.mesh": entry("k", [(float("nan"),) + tetra[0][1:]] + tetra[1:], faces, True),
}
os.makedirs(here, exist_ok=True)
for name, data in seeds.items():
    with open(os.path.join(here, name), "wb") as f:
        f.write(data)
