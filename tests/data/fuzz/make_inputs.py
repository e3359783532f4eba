#!/usr/bin/env python3
"""Writes the minimised fuzz findings in this directory (see README.md). Needs ImageMagick's
`convert` for the one small JPEG they start from; run from this directory."""
import base64, json, struct, subprocess

def quad_gltf(image_uri, name):
    """One textured quad: positions, UVs, indices in a data URI; the image as a file."""
    pos = [0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0]
    uv = [0, 1, 1, 1, 1, 0, 0, 0]
    idx = [0, 1, 2, 0, 2, 3]
    blob = struct.pack("<12f", *pos) + struct.pack("<8f", *uv) + struct.pack("<6H", *idx)
    blob += b"\0" * (-len(blob) % 4)
    doc = {
        "asset": {"version": "2.0", "generator": "tests/data/fuzz/make_inputs.py"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1},
                                    "indices": 2, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
        "textures": [{"source": 0}],
        "images": [{"uri": image_uri, "name": name}],
        "buffers": [{"byteLength": len(blob),
                     "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48},
                        {"buffer": 0, "byteOffset": 48, "byteLength": 32},
                        {"buffer": 0, "byteOffset": 80, "byteLength": 12}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
             "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
            {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}],
    }
    return json.dumps(doc, indent=1)

def jpeg_with_sof(src, height=None, width=None):
    b = bytearray(open(src, "rb").read())
    at = 2
    while b[at] == 0xFF:
        marker, length = b[at + 1], struct.unpack(">H", b[at + 2:at + 4])[0]
        if marker in (0xC0, 0xC1, 0xC2):
            if height is not None:
                b[at + 5:at + 7] = struct.pack(">H", height)
            if width is not None:
                b[at + 7:at + 9] = struct.pack(">H", width)
            return bytes(b)
        at += 2 + length
    raise SystemExit("no SOF marker")

subprocess.run(["convert", "-size", "16x16", "gradient:red-blue", "-quality", "90", "/tmp/fuzz-seed.jpg"], check=True)

# Finding: a JPEG whose SOF claims a height of 16385 (the fuzzer's SOF height mutation of
# Default_metalRoughness.jpg). zune-jpeg decodes the missing rows as grey, and the texture
# reached vkCreateImage with an extent over lavapipe's 16384 (a validation error).
open("jpeg_height_16385.jpg", "wb").write(jpeg_with_sof("/tmp/fuzz-seed.jpg", height=16385))
open("jpeg_height_16385.gltf", "w").write(quad_gltf("jpeg_height_16385.jpg", "jpeg_height_16385"))

# Finding: a SOF width of 65535 (on the 2048x2048 original: 3 GiB resident).
open("jpeg_width_65535.jpg", "wb").write(jpeg_with_sof("/tmp/fuzz-seed.jpg", width=65535))
open("jpeg_width_65535.gltf", "w").write(quad_gltf("jpeg_width_65535.jpg", "jpeg_width_65535"))

# Finding: a GLB header whose total length (2) is under the header's own 12 bytes: gltf 1.4's
# Glb::from_slice subtracted unchecked and panicked ("attempt to subtract with overflow").
open("glb_length_under_header.glb", "wb").write(b"glTF" + struct.pack("<II", 2, 2))

# Finding: seed 20261218, case 26255 (the hour-long run): DamagedHelmet.glb with its images
# array extended by 10000 copies of one image (a buffer view of the binary chunk). Each copy
# was copied out of the buffer and decoded on its own: 10000 x 16 MiB; the fuzzer's 6 GiB cap
# stopped it. Minimised: 1000 images naming one buffer view of a 1024x1024 single-colour PNG
# (about 4 KB), texture 0 using image 0 and texture 1 image 999. Before the fix: 1000 decodes,
# 4 GiB; now only images some texture uses are decoded, each distinct source or content once.
subprocess.run(["convert", "-size", "1024x1024", "xc:#c04080", "PNG24:/tmp/fuzz-solid.png"], check=True)
png = open("/tmp/fuzz-solid.png", "rb").read()
pos = [0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0]
uv = [0, 1, 1, 1, 1, 0, 0, 0]
idx = [0, 1, 2, 0, 2, 3]
geom = struct.pack("<12f", *pos) + struct.pack("<8f", *uv) + struct.pack("<6H", *idx) + b"\0\0"
blob = geom + png
blob += b"\0" * (-len(blob) % 4)
doc = {
    "asset": {"version": "2.0", "generator": "tests/data/fuzz/make_inputs.py"},
    "scene": 0,
    "scenes": [{"nodes": [0, 1]}],
    "nodes": [{"mesh": 0}, {"mesh": 1, "translation": [1.5, 0, 0]}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": m}]}
               for m in (0, 1)],
    "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": t}}} for t in (0, 1)],
    "textures": [{"source": 0}, {"source": 999}],
    "images": [{"bufferView": 3, "mimeType": "image/png"} for _ in range(1000)],
    "buffers": [{"byteLength": len(blob)}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48},
                    {"buffer": 0, "byteOffset": 48, "byteLength": 32},
                    {"buffer": 0, "byteOffset": 80, "byteLength": 12},
                    {"buffer": 0, "byteOffset": len(geom), "byteLength": len(png)}],
    "accessors": [
        {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
        {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
        {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}],
}
text = json.dumps(doc, separators=(",", ":")).encode()
text += b" " * (-len(text) % 4)
glb = b"glTF" + struct.pack("<II", 2, 12 + 8 + len(text) + 8 + len(blob))
glb += struct.pack("<I", len(text)) + b"JSON" + text + struct.pack("<I", len(blob)) + b"BIN\0" + blob
open("many_images_one_view.glb", "wb").write(glb)

# Finding: seed 33, case 22565: Beacon.glb with an accessor's byteOffset moved (5122), so its
# positions read other bytes: finite, but spanning more than f32's range. MikkTSpace (generating
# tangents for the normal map) put every vertex in its first grid cell and indexed past its
# table: a panic. Minimised: one quad at x = -3e38 and +3e38 under a normal texture.
subprocess.run(["convert", "-size", "1x1", "xc:#8080ff", "PNG24:huge_extent_normal.png"], check=True)
doc = json.loads(quad_gltf("huge_extent_normal.png", "huge_extent_normal"))
pos = [-3e38, 0, 0, 3e38, 0, 0, 3e38, 1, 0, -3e38, 1, 0]
uv = [0, 1, 1, 1, 1, 0, 0, 0]
idx = [0, 1, 2, 0, 2, 3]
blob = struct.pack("<12f", *pos) + struct.pack("<8f", *uv) + struct.pack("<6H", *idx)
blob += b"\0" * (-len(blob) % 4)
doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(blob).decode()
doc["accessors"][0]["min"], doc["accessors"][0]["max"] = [-3e38, 0, 0], [3e38, 1, 0]
doc["materials"] = [{"normalTexture": {"index": 0}}]
open("huge_extent_normal_map.gltf", "w").write(json.dumps(doc))
