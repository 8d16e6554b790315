#!/usr/bin/env python3
"""Writes the seeds in corpus/fuzz_image_header/: a tiny picture in each format OpenImageIO
reads that a map might come as (PNG gray, gray+alpha, RGB, 16-bit RGBA; JPEG; EXR scanline
and tiled; TIFF scanline and tiled; HDR; BMP, TGA, PNM, WebP), strips 8200 pixels wide
(reduced while read), and PNG headers that claim more than the budget (crafted here: a
few dozen bytes claiming 60000x60000, and just over the buffered-pixel budget). Needs
oiiotool (openimageio-tools); the output is the same on every run. Run from anywhere:
python3 tests/fuzz/make_image_seeds.py"""
import os, struct, subprocess, zlib

here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus", "fuzz_image_header")
# No command line, software or time in the files: the same bytes every run.
fixed = ["--nosoftwareattrib", "--attrib", "DateTime", "2000:01:01 00:00:00"]


def oiiotool(name, pattern, geometry, channels, *output):
    subprocess.run(["oiiotool", "--pattern", pattern, geometry, str(channels), *fixed, *output,
                    "-o", os.path.join(here, name)], check=True)


def png(width, height, rows):
    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))


os.makedirs(here, exist_ok=True)
oiiotool("gray.png", "checker", "8x8", 1)
oiiotool("gray-alpha.png", "checker", "8x8", 2)
oiiotool("rgb.png", "checker", "8x8", 3)
oiiotool("rgba16.png", "fill:top=0,0,0,1:bottom=1,1,1,0", "8x8", 4, "-d", "uint16")
oiiotool("rgb.jpg", "checker", "16x8", 3)
oiiotool("wide.jpg", "checker", "8200x2", 3)
oiiotool("scanline.exr", "fill:left=0,0,0:right=4,2,1", "8x8", 3, "-d", "half")
oiiotool("tiled.exr", "checker", "8x8", 4, "-d", "float", "--tile", "4", "4")
oiiotool("wide.exr", "checker", "8200x2", 3, "-d", "half")
oiiotool("rgb.tif", "checker", "8x8", 3)
oiiotool("tiled.tif", "checker", "32x32", 4, "--tile", "16", "16")
oiiotool("rgb.hdr", "fill:left=0,0,0:right=4,2,1", "8x8", 3)
for extension in ["bmp", "tga", "pnm", "webp"]:
    oiiotool("rgb." + extension, "checker", "8x8", 3)
with open(os.path.join(here, "claims-60000x60000.png"), "wb") as f:
    f.write(png(60000, 60000, b"\0" * 16))
with open(os.path.join(here, "claims-8193x8193.png"), "wb") as f:
    f.write(png(8193, 8193, b"\0" * 16))
