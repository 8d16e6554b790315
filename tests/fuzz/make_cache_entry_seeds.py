#!/usr/bin/env python3
"""Writes the seeds in corpus/fuzz_cache_entry/: texture-cache entries laid out as
app/cache/texture_cache.cpp writes them (magic "SMRGBA03", key length, key, width, height, XXH3-64
checksum of the pixels, then width * height RGBA bytes, little-endian): a good 4x2 entry,
a 1x1 one with an empty key, and damaged ones (a header claiming 4096x4096 over a few
bytes, a wrong checksum, a truncated entry). Run from anywhere:
python3 tests/fuzz/make_cache_entry_seeds.py (needs python3-xxhash)"""
import os, struct

import xxhash

here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus", "fuzz_cache_entry")


def xxh3(data):  # app/cache/content_hash.hpp's contentHash
    return xxhash.xxh3_64_intdigest(data)


def entry(key, width, height, pixels, checksum=None):
    key = key.encode()
    checksum = xxh3(pixels) if checksum is None else checksum
    return b"SMRGBA03" + struct.pack("<I", len(key)) + key + struct.pack("<IIQ", width, height, checksum) + pixels


pixels = bytes(range(32))
seeds = {
    "good-4x2.rgba": entry("rgba8-max4096-v2|/srv/maps/world.png|1234|0123456789abcdef", 4, 2, pixels),
    "empty-key-1x1.rgba": entry("", 1, 1, b"\x10\x20\x30\xff"),
    "claims-4096x4096.rgba": entry("k", 4096, 4096, pixels[:8]),
    "bad-checksum.rgba": entry("k", 4, 2, pixels, checksum=xxh3(pixels) ^ 1),
    "truncated.rgba": entry("k", 4, 2, pixels)[:-5],
}
os.makedirs(here, exist_ok=True)
for name, data in seeds.items():
    with open(os.path.join(here, name), "wb") as f:
        f.write(data)
