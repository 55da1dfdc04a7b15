#!/usr/bin/env python3
"""Compare the OpenGL (OSMesa) and Specula images over their interior pixels.

    compare.py GL.png SPECULA.png MASK.png OUT_PREFIX [THRESHOLD]

MASK.png comes from gl_reference --mask: non-zero where GL's 3x3 neighbourhood lies on
one facing of adjacent triangles (255 front, 128 back). A pixel counts when that holds and
Specula covers its 3x3 neighbourhood too (any channel above 0: every scene here has a
global ambient term, so a covered pixel is never pure black). Writes OUT_PREFIX.gl.png and
OUT_PREFIX.specula.png with everything else blacked out (for `specula diff`), and prints
one line of key=value pairs. Standard library only (zlib for PNG).
"""
import struct
import sys
import zlib


def read_png(path):
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        sys.exit(f"{path}: not a PNG")
    pos, idat, width = 8, b"", None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            width, height, depth, color, _, _, interlace = struct.unpack(">IIBBBBB", body)
            if depth != 8 or color not in (2, 6) or interlace:
                sys.exit(f"{path}: only 8-bit RGB/RGBA non-interlaced PNGs are read")
            bpp = 3 if color == 2 else 4
        elif kind == b"IDAT":
            idat += body
        elif kind == b"IEND":
            break
    raw = zlib.decompress(idat)
    stride = width * bpp
    rows, prev = [], bytearray(stride)
    for y in range(height):
        ftype = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            if ftype == 1:
                line[i] = (line[i] + a) & 255
            elif ftype == 2:
                line[i] = (line[i] + b) & 255
            elif ftype == 3:
                line[i] = (line[i] + ((a + b) >> 1)) & 255
            elif ftype == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[i] = (line[i] + pred) & 255
        rows.append(line)
        prev = line
    pixels = [[tuple(r[x * bpp:x * bpp + 3]) for x in range(width)] for r in rows]
    return width, height, pixels


def write_png(path, width, height, pixels):
    raw = b"".join(b"\x00" + bytes(c for p in row for c in p) for row in pixels)

    def chunk(kind, body):
        return (struct.pack(">I", len(body)) + kind + body
                + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF))

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)))
        f.write(chunk(b"IDAT", zlib.compress(raw, 6)))
        f.write(chunk(b"IEND", b""))


def main():
    if len(sys.argv) not in (5, 6):
        sys.exit(__doc__)
    gl_path, sp_path, mask_path, prefix = sys.argv[1:5]
    threshold = int(sys.argv[5]) if len(sys.argv) == 6 else 2
    w, h, gl = read_png(gl_path)
    w2, h2, sp = read_png(sp_path)
    w3, h3, mask = read_png(mask_path)
    if (w, h) != (w2, h2) or (w, h) != (w3, h3):
        sys.exit("image sizes differ")
    covered = [[any(p) for p in row] for row in sp]
    black = (0, 0, 0)
    out_gl = [[black] * w for _ in range(h)]
    out_sp = [[black] * w for _ in range(h)]
    n = over = 0
    hist = [0, 0, 0, 0]  # differences 0, 1, 2, more
    worst, worst_at = -1, None
    sum_sq = 0
    sides = {255: [0, 0], 128: [0, 0]}  # facing -> [pixels, max diff]
    gl_only = sp_only = 0
    for y in range(h):
        for x in range(w):
            if any(gl[y][x]) != covered[y][x]:
                if covered[y][x]:
                    sp_only += 1
                else:
                    gl_only += 1
            m = mask[y][x][0]
            if not m:
                continue
            if not all(covered[y + dy][x + dx] for dy in (-1, 0, 1) for dx in (-1, 0, 1)):
                continue
            a, b = gl[y][x], sp[y][x]
            d = max(abs(a[c] - b[c]) for c in range(3))
            sum_sq += sum((a[c] - b[c]) ** 2 for c in range(3))
            n += 1
            hist[min(d, 3)] += 1
            if d > threshold:
                over += 1
            if d > worst:
                worst, worst_at = d, (x, y, a, b)
            side = sides[255 if m == 255 else 128]
            side[0] += 1
            side[1] = max(side[1], d)
            out_gl[y][x], out_sp[y][x] = a, b
    write_png(prefix + ".gl.png", w, h, out_gl)
    write_png(prefix + ".specula.png", w, h, out_sp)
    if n == 0:
        sys.exit("no interior pixels")
    x, y, a, b = worst_at
    print(f"interior={n} front={sides[255][0]} back={sides[128][0]} "
          f"max={worst} max_front={sides[255][1]} max_back={sides[128][1]} "
          f"over{threshold}={over / n:.6f} rmse={(sum_sq / (3 * n)) ** 0.5:.4f} "
          f"hist0/1/2/3+={hist[0]}/{hist[1]}/{hist[2]}/{hist[3]} "
          f"worst_at=({x},{y}) gl={a} specula={b} "
          f"coverage_only_gl={gl_only} coverage_only_specula={sp_only}")


if __name__ == "__main__":
    main()
