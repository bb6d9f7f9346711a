#!/usr/bin/env python3
"""Writes the mesh and texture files of the study scenes in scenes/ (standard library only):

  scenes/checker.png        128x128 sRGB checkerboard, 2x2-texel cells (texture-checker.json)
  scenes/bars.obj           thin vertical bars and horizontal wires (thin-geometry.json)
  scenes/stairs.gltf/.bin   a small stepped block as glTF 2.0, baseColorFactor only (gltf-stairs.json)
  scenes/bumpy.gltf/.bin    a bumpy sphere of 81 920 triangles (an icosphere subdivided 6 times, its
                            radius modulated), glTF 2.0 with 32-bit indices (dense-mesh.json)

Run from anywhere: python3 tools/make_scene_assets.py. The outputs are committed; the script
documents how they were made and remakes them byte for byte.
"""
import json
import math
import struct
import zlib
from pathlib import Path

SCENES = Path(__file__).resolve().parent.parent / "scenes"


def write_png(path, width, height, rows):
    """rows: list of bytes objects, 3 bytes (RGB) per pixel."""
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    raw = b"".join(b"\x00" + row for row in rows)
    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
    path.write_bytes(png)


def checker():
    size, cell = 128, 2
    light, dark = bytes([230, 230, 230]), bytes([25, 25, 25])
    rows = []
    for y in range(size):
        rows.append(b"".join(light if ((x // cell) + (y // cell)) % 2 == 0 else dark for x in range(size)))
    write_png(SCENES / "checker.png", size, size, rows)


def box_faces(lo, hi):
    """The 6 quads of an axis-aligned box, counter-clockwise seen from outside, as corner lists."""
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    return [
        [(x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)],  # +z
        [(x1, y0, z0), (x0, y0, z0), (x0, y1, z0), (x1, y1, z0)],  # -z
        [(x1, y0, z1), (x1, y0, z0), (x1, y1, z0), (x1, y1, z1)],  # +x
        [(x0, y0, z0), (x0, y0, z1), (x0, y1, z1), (x0, y1, z0)],  # -x
        [(x0, y1, z1), (x1, y1, z1), (x1, y1, z0), (x0, y1, z0)],  # +y
        [(x0, y0, z0), (x1, y0, z0), (x1, y0, z1), (x0, y0, z1)],  # -y
    ]


def bars():
    boxes = []
    # 9 vertical bars, 1 cm thick, spanning the box's height, 0.3 in front of the back wall.
    for i in range(9):
        x = -0.8 + 0.2 * i
        w = 0.005 if i % 2 == 0 else 0.0025
        boxes.append(((x - w, -1.0, -0.3 - w), (x + w, 1.0, -0.3 + w)))
    # 5 horizontal wires nearer the camera, thinner still.
    for j in range(5):
        y = -0.6 + 0.3 * j
        h = 0.002
        boxes.append(((-1.0, y - h, 0.2 - h), (1.0, y + h, 0.2 + h)))
    lines = ["# thin bars and wires for scenes/thin-geometry.json (tools/make_scene_assets.py)"]
    faces = []
    for lo, hi in boxes:
        for quad in box_faces(lo, hi):
            base = len([l for l in lines if l.startswith("v ")]) + 1
            for p in quad:
                lines.append("v {:.6g} {:.6g} {:.6g}".format(*p))
            faces.append("f {} {} {} {}".format(base, base + 1, base + 2, base + 3))
    (SCENES / "bars.obj").write_text("\n".join(lines + ["g bars"] + faces) + "\n")


def stairs():
    # Three steps of a staircase in [-1, 1] x [-1, 1] x [-1, 1] (object space), one triangle list.
    positions, indices = [], []
    for k in range(3):
        lo = (-1.0, -1.0, -1.0 + 2.0 * k / 3.0)
        hi = (1.0, -1.0 + 2.0 * (3 - k) / 3.0, -1.0 + 2.0 * (k + 1) / 3.0)
        for quad in box_faces(lo, hi):
            base = len(positions)
            positions.extend(quad)
            indices.extend([base, base + 1, base + 2, base, base + 2, base + 3])
    pos_bytes = b"".join(struct.pack("<3f", *p) for p in positions)
    idx_bytes = b"".join(struct.pack("<H", i) for i in indices)
    (SCENES / "stairs.bin").write_bytes(pos_bytes + idx_bytes)
    lo = [min(p[a] for p in positions) for a in range(3)]
    hi = [max(p[a] for p in positions) for a in range(3)]
    half = math.sqrt(0.5)
    gltf = {
        "asset": {"version": "2.0", "generator": "hab tools/make_scene_assets.py"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        # The node turns the stairs a quarter turn about +y: the steps climb towards +x.
        "nodes": [{"name": "stairs", "mesh": 0, "rotation": [0.0, half, 0.0, half]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0, "mode": 4}]}],
        "materials": [{"name": "sand", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.7, 0.45, 1.0]}}],
        "buffers": [{"uri": "stairs.bin", "byteLength": len(pos_bytes) + len(idx_bytes)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": len(pos_bytes), "target": 34962},
            {"buffer": 0, "byteOffset": len(pos_bytes), "byteLength": len(idx_bytes), "target": 34963},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": len(positions), "type": "VEC3", "min": lo, "max": hi},
            {"bufferView": 1, "componentType": 5123, "count": len(indices), "type": "SCALAR"},
        ],
    }
    (SCENES / "stairs.gltf").write_text(json.dumps(gltf, indent=1) + "\n")


def bumpy(subdivisions=6):
    # An icosahedron, each triangle split into 4 `subdivisions` times (20 * 4^6 = 81 920
    # triangles), its vertices pushed out to a radius that varies over the sphere, so that
    # normals change everywhere and no two neighbouring triangles are coplanar.
    t = (1.0 + math.sqrt(5.0)) / 2.0
    points = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
              (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    points = [tuple(c / math.sqrt(sum(x * x for x in p)) for c in p) for p in points]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
             (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11),
             (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    for _ in range(subdivisions):
        middle = {}

        def midpoint(a, b):
            key = (min(a, b), max(a, b))
            if key not in middle:
                m = tuple((points[a][k] + points[b][k]) / 2.0 for k in range(3))
                n = math.sqrt(sum(x * x for x in m))
                points.append(tuple(x / n for x in m))
                middle[key] = len(points) - 1
            return middle[key]

        split = []
        for a, b, c in faces:
            ab, bc, ca = midpoint(a, b), midpoint(b, c), midpoint(c, a)
            split += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = split
    positions = []
    for x, y, z in points:
        r = 1.0 + 0.12 * math.sin(5.0 * x + 1.0) * math.sin(6.0 * y) * math.sin(7.0 * z + 0.5)
        positions.append((r * x, r * y, r * z))
    pos_bytes = b"".join(struct.pack("<3f", *p) for p in positions)
    idx_bytes = b"".join(struct.pack("<3I", *f) for f in faces)
    (SCENES / "bumpy.bin").write_bytes(pos_bytes + idx_bytes)
    lo = [min(struct.unpack("<f", struct.pack("<f", p[a]))[0] for p in positions) for a in range(3)]
    hi = [max(struct.unpack("<f", struct.pack("<f", p[a]))[0] for p in positions) for a in range(3)]
    gltf = {
        "asset": {"version": "2.0", "generator": "hab tools/make_scene_assets.py"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "bumpy", "mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0, "mode": 4}]}],
        "materials": [{"name": "clay", "pbrMetallicRoughness": {"baseColorFactor": [0.7, 0.55, 0.4, 1.0]}}],
        "buffers": [{"uri": "bumpy.bin", "byteLength": len(pos_bytes) + len(idx_bytes)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": len(pos_bytes), "target": 34962},
            {"buffer": 0, "byteOffset": len(pos_bytes), "byteLength": len(idx_bytes), "target": 34963},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": len(positions), "type": "VEC3", "min": lo, "max": hi},
            {"bufferView": 1, "componentType": 5125, "count": 3 * len(faces), "type": "SCALAR"},
        ],
    }
    (SCENES / "bumpy.gltf").write_text(json.dumps(gltf, indent=1) + "\n")


if __name__ == "__main__":
    checker()
    bars()
    stairs()
    bumpy()
