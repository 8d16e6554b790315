"""Pictures for the VM test: QEMU's screendumps (PPM P6), spheremap's references (PNG
or PPM), and a fuzzy comparison. Standard library only."""
import struct
import zlib


class Image:
    def __init__(self, width, height, rgb):
        assert len(rgb) == width * height * 3, "pixel data does not match the size"
        self.width, self.height, self.rgb = width, height, bytes(rgb)

    def size(self):
        return f"{self.width}x{self.height}"

    def lit_fraction(self):
        """Share of bytes that are not 0: ~0 for a black screen."""
        return 1.0 - self.rgb.count(0) / max(1, len(self.rgb))

    def varied_fraction(self):
        """Share of pixels unlike the first one: 0 for a flat colour (a clear, no picture)."""
        first = self.rgb[:3]
        return sum(self.rgb[i:i + 3] != first for i in range(0, len(self.rgb), 3)) / (self.width * self.height)


def read(path):
    with open(path, "rb") as f:
        data = f.read()
    if data.startswith(b"\x89PNG\r\n\x1a\n"):
        return _png(data)
    if data.startswith(b"P6"):
        return _ppm(data)
    raise ValueError(f"{path}: neither PNG nor binary PPM")


def _ppm(data):
    # Header: P6, width, height, maxval, separated by whitespace or #-comments; then one
    # whitespace byte and the RGB rows, top row first.
    fields, pos = [], 0
    while len(fields) < 4:
        while data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b"#":
            pos = data.index(b"\n", pos)
            continue
        end = pos
        while not data[end:end + 1].isspace():
            end += 1
        fields.append(data[pos:end])
        pos = end
    width, height, maxval = (int(x) for x in fields[1:])
    if maxval != 255:
        raise ValueError(f"PPM maxval {maxval}: only 8-bit is read")
    pos += 1
    return Image(width, height, data[pos:pos + width * height * 3])


def _png(data):
    # 8-bit RGB/RGBA, not interlaced: what spheremap's writer (OpenImageIO) produces.
    pos, idat, header = 8, [], None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            break
    width, height, depth, colour, _, _, interlace = header
    if depth != 8 or colour not in (2, 6) or interlace:
        raise ValueError(f"PNG depth {depth} colour type {colour} interlace {interlace}: not read")
    bpp = 3 if colour == 2 else 4
    raw = zlib.decompress(b"".join(idat))
    stride = width * bpp
    prev = bytearray(stride)
    out = bytearray()
    for y in range(height):
        start = y * (stride + 1)
        kind, row = raw[start], bytearray(raw[start + 1:start + 1 + stride])
        if kind == 1:  # Sub
            for i in range(bpp, stride):
                row[i] = (row[i] + row[i - bpp]) & 255
        elif kind == 2:  # Up
            row = bytearray((a + b) & 255 for a, b in zip(row, prev))
        elif kind == 3:  # Average
            for i in range(stride):
                left = row[i - bpp] if i >= bpp else 0
                row[i] = (row[i] + ((left + prev[i]) >> 1)) & 255
        elif kind == 4:  # Paeth
            for i in range(stride):
                a = row[i - bpp] if i >= bpp else 0
                b, c = prev[i], prev[i - bpp] if i >= bpp else 0
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                row[i] = (row[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        prev = row
        out += row
    if bpp == 4:
        del out[3::4]  # drop alpha: the screen has none
    return Image(width, height, out)


def compare(a, b, tolerance):
    """(share of pixels with some channel off by more than tolerance, largest difference).
    Rows that are byte-identical are skipped, so near-equal pictures compare fast."""
    if (a.width, a.height) != (b.width, b.height):
        raise ValueError(f"sizes differ: {a.size()} vs {b.size()}")
    bad = worst = 0
    stride = a.width * 3
    for y in range(a.height):
        ra, rb = a.rgb[y * stride:(y + 1) * stride], b.rgb[y * stride:(y + 1) * stride]
        if ra == rb:
            continue
        for i in range(0, stride, 3):
            d = max(abs(ra[i] - rb[i]), abs(ra[i + 1] - rb[i + 1]), abs(ra[i + 2] - rb[i + 2]))
            if d > tolerance:
                bad += 1
            worst = max(worst, d)
    return bad / (a.width * a.height), worst
