#!/usr/bin/env python3
"""Checks rendered frames (what `anim-bake render` writes) without image
libraries: PNG (8-bit, not interlaced) and scanline EXR (no compression or
ZIP, half or float channels) are decoded here.

    image_check.py colours MIN FILE.png...
        every image has at least MIN distinct RGB values (a camera inside a
        wall sees one flat colour)
    skirt MIN FILE.png...
        every image shows at least MIN pixels of the default character's
        skirt (its red, lit or in shade; nothing else in the test scenes is
        that red)
    framed MARGIN MINPART FILE.exr...
        the character's silhouette (the pixels with a depth AOV 'Z' below
        1e9; render against a scene with nothing else in view) covers at
        least MINPART of each image and keeps MARGIN pixels from every edge
    fill DEPTH OUT.png WIDTH HEIGHT R G B
        writes an RGB PNG of 8 or 16 bits per channel, every pixel (R, G, B)
        (test input for `anim-bake diff`)

Prints one line per image; the exit status is 1 if any image fails.
"""
import itertools
import struct
import sys
import zlib

SHIFT = bytes((b - 128) & 255 for b in range(256))


def read_png(path):
    """(width, height, rows of RGB bytes)"""
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(path + ": not a PNG")
    pos, idat = 8, b""
    while pos < len(data):
        (n,) = struct.unpack(">I", data[pos:pos + 4])
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, ctype, _, _, interlace = struct.unpack(">IIBBBBB", body)
            if depth != 8 or interlace or ctype not in (0, 2, 4, 6):
                raise ValueError(path + ": only 8-bit, non-interlaced PNG")
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    bpp = {0: 1, 2: 3, 4: 2, 6: 4}[ctype]
    raw, stride = zlib.decompress(idat), w * bpp
    prev, rows, i = bytearray(stride), [], 0
    for _ in range(h):
        kind, line = raw[i], bytearray(raw[i + 1:i + 1 + stride])
        i += 1 + stride
        for x in range(stride):
            a = line[x - bpp] if x >= bpp else 0
            b = prev[x]
            c = prev[x - bpp] if x >= bpp else 0
            if kind == 1:
                line[x] = (line[x] + a) & 255
            elif kind == 2:
                line[x] = (line[x] + b) & 255
            elif kind == 3:
                line[x] = (line[x] + (a + b) // 2) & 255
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        prev = line
        grey = ctype in (0, 4)
        rows.append(bytes(v for k in range(w)
                          for v in ((line[k * bpp],) * 3 if grey else line[k * bpp:k * bpp + 3])))
    return w, h, rows


def read_exr_channel(path, want):
    """(width, height, row-major list of one channel's values as float)"""
    data = open(path, "rb").read()
    if data[:4] != b"\x76\x2f\x31\x01":
        raise ValueError(path + ": not an EXR")
    pos, attrs = 8, {}
    while data[pos] != 0:
        name_end = data.index(b"\0", pos)
        type_end = data.index(b"\0", name_end + 1)
        name = data[pos:name_end].decode()
        (size,) = struct.unpack("<i", data[type_end + 1:type_end + 5])
        attrs[name] = data[type_end + 5:type_end + 5 + size]
        pos = type_end + 5 + size
    pos += 1
    chans, p = [], attrs["channels"]
    while p[0] != 0:
        end = p.index(b"\0")
        (ptype,) = struct.unpack("<i", p[end + 1:end + 5])
        chans.append((p[:end].decode(), ptype))
        p = p[end + 17:]
    compression = attrs["compression"][0]
    if compression not in (0, 3):
        raise ValueError(path + ": only uncompressed or ZIP EXR")
    x0, y0, x1, y1 = struct.unpack("<iiii", attrs["dataWindow"])
    w, h = x1 - x0 + 1, y1 - y0 + 1
    lines = 16 if compression == 3 else 1
    nchunks = (h + lines - 1) // lines
    offsets = struct.unpack("<%dQ" % nchunks, data[pos:pos + 8 * nchunks])
    size_of = {1: 2, 2: 4, 0: 4}
    out = []
    for off in offsets:
        y, n = struct.unpack("<ii", data[off:off + 8])
        block = data[off + 8:off + 8 + n]
        count = min(lines, y1 - y + 1)
        full = count * w * sum(size_of[t] for _, t in chans)
        if n < full:
            d = zlib.decompress(block)
            # Undo the predictor (each byte stored as the difference to the
            # one before, plus 128): a running sum, modulo 256.
            steps = d[:1] + d[1:].translate(SHIFT)
            t = bytes(map((255).__and__, itertools.accumulate(steps)))
            half = (len(t) + 1) // 2  # undo the interleaving
            block = bytearray(len(t))
            block[0::2] = t[:half]
            block[1::2] = t[half:]
        q = 0
        for _ in range(count):
            for name, ptype in chans:
                span = w * size_of[ptype]
                if name == want:
                    fmt = "<%d%s" % (w, {1: "e", 2: "f", 0: "I"}[ptype])
                    out.extend(float(v) for v in struct.unpack(fmt, bytes(block[q:q + span])))
                q += span
    if len(out) != w * h:
        raise ValueError("%s: no channel '%s'" % (path, want))
    return w, h, out


def colours(minimum, path):
    w, h, rows = read_png(path)
    distinct = {row[i:i + 3] for row in rows for i in range(0, 3 * w, 3)}
    return len(distinct) >= minimum, "%d distinct colours" % len(distinct)


def skirt(minimum, path):
    w, h, rows = read_png(path)
    red = sum(1 for row in rows for i in range(0, 3 * w, 3)
              if row[i] >= 40 and row[i] > 2 * row[i + 1] and row[i] > 1.4 * row[i + 2])
    return red >= minimum, "%d skirt pixels" % red


def framed(margin, minpart, path):
    w, h, z = read_exr_channel(path, "Z")
    xs = [i % w for i, v in enumerate(z) if v < 1e9]
    ys = [i // w for i, v in enumerate(z) if v < 1e9]
    if len(xs) < minpart * w * h:
        return False, "the silhouette covers %d of %d pixels" % (len(xs), w * h)
    box = (min(xs), min(ys), max(xs), max(ys))
    inside = box[0] >= margin and box[1] >= margin and box[2] < w - margin and box[3] < h - margin
    return inside, "silhouette x %d..%d y %d..%d in %dx%d" % (box[0], box[2], box[1], box[3], w, h)


def fill(depth, path, w, h, rgb):
    """Writes a WxH RGB PNG of `depth` bits, every pixel rgb."""
    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(
            ">I", zlib.crc32(kind + body) & 0xFFFFFFFF)
    pixel = b"".join(struct.pack(">H" if depth == 16 else "B", v) for v in rgb)
    raw = b"".join(b"\0" + pixel * w for _ in range(h))
    png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, depth, 2, 0, 0, 0))
           + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
    open(path, "wb").write(png)


def main(argv):
    if len(argv) == 8 and argv[0] == "fill":
        fill(int(argv[1]), argv[2], int(argv[3]), int(argv[4]), [int(v) for v in argv[5:8]])
        return
    if len(argv) < 3 or argv[0] not in ("colours", "skirt", "framed"):
        sys.exit(__doc__)
    failed = False
    if argv[0] in ("colours", "skirt"):
        count = colours if argv[0] == "colours" else skirt
        results = [(f, count(int(argv[1]), f)) for f in argv[2:]]
    else:
        results = [(f, framed(int(argv[1]), float(argv[2]), f)) for f in argv[3:]]
    for f, (ok, what) in results:
        print("%s %s: %s" % ("ok" if ok else "FAIL", f, what))
        failed = failed or not ok
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main(sys.argv[1:])
