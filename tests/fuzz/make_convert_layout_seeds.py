#!/usr/bin/env python3
"""Writes the seeds in corpus/fuzz_convert_layout/: a small gradient picture in each layout
convert knows (equirectangular, cube cross and strip each way round, a mirror ball found
by its shape and one with its circle given), in fuzz_convert_layout.cpp's format: width-1,
height-1, the layout's byte, the ball's circle (x, y, r), then float RGB texels. Writes the
same bytes on every run: python3 tests/fuzz/make_convert_layout_seeds.py"""
import os, struct

here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus", "fuzz_convert_layout")


def seed(name, width, height, layout, circle=(0, 0, 0)):
    texels = []
    for y in range(height):
        for x in range(width):
            texels += [0.1 + x / width, 0.2 + y / height, 0.5]
    data = bytes([width - 1, height - 1, layout, *circle]) + struct.pack("<%df" % len(texels), *texels)
    with open(os.path.join(here, name), "wb") as f:
        f.write(data)


os.makedirs(here, exist_ok=True)
# The layout byte, modulo 9: 0 auto, 1 equirect, 2/3 cross across/down, 4/5 strip across/down,
# 6 ball (odd: its circle given), 7 cross either way, 8 strip either way.
seed("equirect-32x16", 32, 16, 0)
seed("cross-h-32x24", 32, 24, 2)
seed("cross-v-24x32", 24, 32, 3)
seed("strip-h-48x8", 48, 8, 4)
seed("strip-v-8x48", 8, 48, 5)
seed("ball-24x24", 24, 24, 6)
seed("ball-circle-40x30", 40, 30, 15, (20, 15, 12))
seed("cross-either-32x24", 32, 24, 7)
seed("strip-either-48x8", 48, 8, 8)
