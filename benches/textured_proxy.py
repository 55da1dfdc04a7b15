#!/usr/bin/env python3
"""Writes a stand-in for a textured real-world glTF asset (the size of Khronos's
DamagedHelmet: 46,464 triangles and five 2048 x 2048 JPEG textures: base colour,
metallic-roughness, emissive, occlusion and a normal map), for measuring what loading
and decoding textures costs: `specula render proxy/proxy.gltf --width 1024 --height
1024 --backend cpu`, timed with /usr/bin/time -v. Needs numpy and Pillow.

usage: textured_proxy.py OUTPUT_FOLDER
"""
import base64, json, os, struct, sys

import numpy as np
from PIL import Image

out = sys.argv[1]
os.makedirs(out, exist_ok=True)
side = 2048
rng = np.random.default_rng(7)
y, x = np.mgrid[0:side, 0:side] / side
noise = lambda: rng.random((side // 16, side // 16)).repeat(16, 0).repeat(16, 1)
images = {
    "base": np.stack([0.5 + 0.4 * np.sin(20 * x), 0.4 + 0.3 * noise(), 0.3 + 0.2 * np.cos(13 * y)], -1),
    "mr": np.stack([np.zeros_like(x), 0.3 + 0.6 * noise(), (noise() > 0.5) * 1.0], -1),
    "emissive": np.stack([(noise() > 0.97) * 1.0] * 3, -1),
    "occlusion": np.stack([0.6 + 0.4 * noise()] * 3, -1),
    "normal": np.stack([0.5 + 0.2 * np.sin(40 * x), 0.5 + 0.2 * np.cos(40 * y), np.full_like(x, 0.9)], -1),
}
for name, rgb in images.items():
    Image.fromarray((np.clip(rgb, 0, 1) * 255).astype(np.uint8)).save(f"{out}/{name}.jpg", quality=90)

slices, stacks = 176, 132
vertices = []
for j in range(stacks + 1):
    theta = np.pi * j / stacks
    for i in range(slices + 1):
        phi = 2 * np.pi * i / slices
        n = (np.sin(theta) * np.cos(phi), np.cos(theta), np.sin(theta) * np.sin(phi))
        vertices.append((*n, *n, i / slices, j / stacks))
indices = []
for j in range(stacks):
    for i in range(slices):
        a = j * (slices + 1) + i
        b = a + slices + 1
        indices += [a, b, a + 1, a + 1, b, b + 1]
vbytes = b"".join(struct.pack("<8f", *v) for v in vertices)
ibytes = struct.pack(f"<{len(indices)}I", *indices)
with open(f"{out}/proxy.bin", "wb") as f:
    f.write(vbytes + ibytes)
n = len(vertices)
gltf = {
    "asset": {"version": "2.0"},
    "scene": 0,
    "scenes": [{"nodes": [0]}],
    "nodes": [{"mesh": 0}],
    "buffers": [{"uri": "proxy.bin", "byteLength": len(vbytes) + len(ibytes)}],
    "bufferViews": [
        {"buffer": 0, "byteOffset": 0, "byteLength": len(vbytes), "byteStride": 32},
        {"buffer": 0, "byteOffset": len(vbytes), "byteLength": len(ibytes)},
    ],
    "accessors": [
        {"bufferView": 0, "byteOffset": 0, "componentType": 5126, "count": n, "type": "VEC3",
         "min": [-1, -1, -1], "max": [1, 1, 1]},
        {"bufferView": 0, "byteOffset": 12, "componentType": 5126, "count": n, "type": "VEC3"},
        {"bufferView": 0, "byteOffset": 24, "componentType": 5126, "count": n, "type": "VEC2"},
        {"bufferView": 1, "componentType": 5125, "count": len(indices), "type": "SCALAR"},
    ],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2},
                                "indices": 3, "material": 0}]}],
    "images": [{"uri": f"{name}.jpg"} for name in images],
    "textures": [{"source": k} for k in range(5)],
    "materials": [{
        "pbrMetallicRoughness": {"baseColorTexture": {"index": 0},
                                 "metallicRoughnessTexture": {"index": 1}},
        "emissiveFactor": [1, 1, 1], "emissiveTexture": {"index": 2},
        "occlusionTexture": {"index": 3}, "normalTexture": {"index": 4},
    }],
}
with open(f"{out}/proxy.gltf", "w") as f:
    json.dump(gltf, f, indent=1)
