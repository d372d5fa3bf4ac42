"""Images the e2e tests read without third-party modules: OpenCV's PNGs and xwd's screenshots, and
their correlation."""
import struct
import zlib


def png(path):
    """An 8-bit RGB/RGBA PNG (what OpenCV writes) as rows of grey."""
    data = open(path, "rb").read()
    w, h, depth, ctype = struct.unpack(">IIBB", data[16:26])
    idat, pos = b"", 8
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        if kind == b"IDAT": idat += data[pos + 8:pos + 8 + n]
        pos += 12 + n
    raw, ch = zlib.decompress(idat), {0: 1, 2: 3, 6: 4}[ctype]
    stride, rows, prev = w * ch, [], bytearray(w * ch)
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - ch] if i >= ch else 0
            b, c = prev[i], prev[i - ch] if i >= ch else 0
            p = a + b - c
            pr = a if abs(p - a) <= abs(p - b) and abs(p - a) <= abs(p - c) else (b if abs(p - b) <= abs(p - c) else c)
            line[i] = (line[i] + (0, a, b, (a + b) // 2, pr)[f]) & 255
        rows.append([sum(line[x * ch:x * ch + 3]) / 3 for x in range(w)])
        prev = line
    return rows


def xwd(path):
    """xwd's ZPixmap of 24-bit depth (Xvfb's default screen) in 24- or 32-bit pixels as rows of (r, g, b)."""
    d = open(path, "rb").read()
    h = struct.unpack(">25I", d[:100])
    size, fmt, depth, w, hgt, order, bpp, bpl, rm, gm, bm, ncol = h[0], h[2], h[3], h[4], h[5], h[7], h[11], h[12], h[14], h[15], h[16], h[19]
    assert fmt == 2 and depth == 24 and bpp in (24, 32) and (rm, gm, bm) == (0xff0000, 0xff00, 0xff), (fmt, depth, bpp, rm, gm, bm)
    pix, rows, n = d[size + 12 * ncol:], [], bpp // 8
    for y in range(hgt):
        line = pix[y * bpl:y * bpl + n * w]
        vals = [int.from_bytes(line[i:i + n], "little" if order == 0 else "big") for i in range(0, n * w, n)]
        rows.append([(v >> 16 & 255, v >> 8 & 255, v & 255) for v in vals])
    return rows


def correlation(a, b, ys, xs, skip_row, dx=0, dy=0):
    """The correlation of grey rows a, shifted by (dx, dy), against b over rows ys and columns xs,
    rows within 2 of skip_row (an overlay's horizon line) left out; and a's variance there."""
    va, vb = [], []
    for y in ys:
        if abs(y - skip_row) <= 2: continue
        for x in xs: va.append(a[y + dy][x + dx]); vb.append(b[y][x])
    ma, mb = sum(va) / len(va), sum(vb) / len(vb)
    sab = sum((p - ma) * (q - mb) for p, q in zip(va, vb)); saa = sum((p - ma) ** 2 for p in va); sbb = sum((q - mb) ** 2 for q in vb)
    return (sab / (saa * sbb) ** 0.5 if saa > 0 and sbb > 0 else 0), saa / len(va)
