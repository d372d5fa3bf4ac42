#!/usr/bin/env python3
"""Writes a PNG of a given size, channel count and bit depth (tests only: the frame fuzz cases of
the e2e scripts). Usage: write_png.py OUT WIDTH HEIGHT CHANNELS BITS [TRUNCATE_TO_BYTES]"""
import struct, sys, zlib

out, w, h, ch, bits = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
colour = {1: 0, 3: 2, 4: 6}[ch]
bpp = ch * bits // 8
row = bytes((x * 37 + 11) % 256 for x in range(w * bpp))
raw = b"".join(b"\0" + row for _ in range(h))
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, bits, colour, 0, 0, 0)) + \
      chunk(b"IDAT", zlib.compress(raw, 1)) + chunk(b"IEND", b"")
if len(sys.argv) > 6:
    png = png[:int(sys.argv[6])]
open(out, "wb").write(png)
