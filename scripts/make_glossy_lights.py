#!/usr/bin/env python3
"""Writes glossy_lights.gltf: a dark glossy floor (GGX roughness 0.15, metallic) under five small
bright square lights, seen at a grazing angle, so most of the picture is the lights' glossy
reflections: the case adaptive sampling is for (scripts/adaptive_compare.py). Standard library only.

    python3 scripts/make_glossy_lights.py OUT_DIR
"""
import base64
import json
import struct
import sys
from pathlib import Path


def quad(cx, cy, cz, half, down):
    p = [(cx - half, cy, cz - half), (cx + half, cy, cz - half), (cx + half, cy, cz + half), (cx - half, cy, cz + half)]
    n = (0.0, -1.0, 0.0) if down else (0.0, 1.0, 0.0)
    # Counter-clockwise seen from the side the normal points to.
    idx = [0, 1, 2, 0, 2, 3] if down else [0, 2, 1, 0, 3, 2]
    return p, n, idx


def main():
    out = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
    out.mkdir(parents=True, exist_ok=True)
    meshes = [("floor", quad(0.0, 0.0, 0.0, 4.0, False), 0)]
    for k, x in enumerate([-1.6, -0.8, 0.0, 0.8, 1.6]):
        meshes.append((f"light{k}", quad(x, 1.2, -0.5 + 0.3 * k, 0.06, True), 1))
    blob = b""
    accessors, views, gltf_meshes, nodes = [], [], [], []
    for name, (pos, n, idx), material in meshes:
        p_off = len(blob)
        blob += b"".join(struct.pack("<3f", *v) for v in pos)
        n_off = len(blob)
        blob += b"".join(struct.pack("<3f", *n) for _ in pos)
        i_off = len(blob)
        blob += struct.pack(f"<{len(idx)}H", *idx)
        blob += b"\0" * (-len(blob) % 4)
        base = len(views)
        views += [{"buffer": 0, "byteOffset": p_off, "byteLength": 48},
                  {"buffer": 0, "byteOffset": n_off, "byteLength": 48},
                  {"buffer": 0, "byteOffset": i_off, "byteLength": 2 * len(idx)}]
        lo = [min(v[i] for v in pos) for i in range(3)]
        hi = [max(v[i] for v in pos) for i in range(3)]
        a = len(accessors)
        accessors += [{"bufferView": base, "componentType": 5126, "count": 4, "type": "VEC3", "min": lo, "max": hi},
                      {"bufferView": base + 1, "componentType": 5126, "count": 4, "type": "VEC3"},
                      {"bufferView": base + 2, "componentType": 5123, "count": len(idx), "type": "SCALAR"}]
        gltf_meshes.append({"name": name, "primitives": [{"attributes": {"POSITION": a, "NORMAL": a + 1}, "indices": a + 2, "material": material}]})
        nodes.append({"mesh": len(gltf_meshes) - 1})
    # Camera 0.5 m above the floor at z = 3, looking 22 degrees down at the lit part.
    nodes.append({"camera": 0, "translation": [0.0, 0.5, 3.0], "rotation": [-0.1908, 0.0, 0.0, 0.9816]})
    doc = {
        "asset": {"version": "2.0", "generator": "vkrt scripts/make_glossy_lights.py"},
        "extensionsUsed": ["KHR_materials_emissive_strength"],
        "scene": 0,
        "scenes": [{"nodes": list(range(len(nodes)))}],
        "nodes": nodes,
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.7, "znear": 0.01, "aspectRatio": 1.0}}],
        "meshes": gltf_meshes,
        "materials": [
            {"name": "glossy floor", "pbrMetallicRoughness": {"baseColorFactor": [0.6, 0.6, 0.65, 1.0], "metallicFactor": 1.0, "roughnessFactor": 0.15}},
            {"name": "small light", "emissiveFactor": [1.0, 0.9, 0.8], "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 40.0}},
             "pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0], "metallicFactor": 0.0}},
        ],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": len(blob), "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}],
    }
    (out / "glossy_lights.gltf").write_text(json.dumps(doc, indent=1))
    print(out / "glossy_lights.gltf")


if __name__ == "__main__":
    main()
