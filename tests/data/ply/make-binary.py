"""Writes tri-binary.ply, the binary little-endian copy of tri.ply (same header, same
values), for tests/it/obj_ply.rs. Run from this folder: python3 make-binary.py"""

import struct

lines = open("tri.ply").read().splitlines()
end = lines.index("end_header")
header = [
    "format binary_little_endian 1.0" if line.startswith("format ") else line
    for line in lines[: end + 1]
]
vertex_count = int(next(l for l in header if l.startswith("element vertex")).split()[2])
body = b""
for line in lines[end + 1 : end + 1 + vertex_count]:
    numbers = line.split()
    body += struct.pack("<8f", *map(float, numbers[:8]))
    body += struct.pack("<4B", *map(int, numbers[8:]))
for line in lines[end + 1 + vertex_count :]:
    count, *corners = map(int, line.split())
    body += struct.pack("<B", count) + struct.pack(f"<{count}i", *corners)
with open("tri-binary.ply", "wb") as out:
    out.write(("\n".join(header) + "\n").encode("ascii") + body)
