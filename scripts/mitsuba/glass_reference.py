#!/usr/bin/env python3
"""A glass scene as glTF 2.0 and its Mitsuba 3 reference render (an independent check of vkrt's
KHR_materials_transmission + KHR_materials_volume + KHR_materials_ior).

Writes tests/data/glass/glass.gltf + glass.bin (world-space triangles, no normals, no texcoords:
vkrt shades them flat, with the geometric normal) and renders the very same numpy arrays with
Mitsuba 3 (mi.Mesh, face normals) into two independent halves, mitsuba_half_a.exr and
mitsuba_half_b.exr (float32 RGBA, linear, A = 1), so a test can estimate the reference's own
noise from their difference.

The scene: a grey Lambertian floor and back wall with red, green and blue strips on the floor,
one rectangular one-sided area light overhead facing down, and three glass objects: a smooth
sphere, a rough sphere (roughness 0.5, GGX alpha 0.25) and an orange absorbing box (Beer-Lambert
through KHR_materials_volume's attenuation). No environment (the light's radiance is above 1, so
vkrt lights the file by its emitters alone).

Conventions matched with vkrt (README.md, glTF section; scripts/mitsuba/compare.py):
- non-emissive surfaces are shaded on both faces: Mitsuba's diffuse wrapped in `twosided`;
- emissive triangles are one-sided lights on the counter-clockwise side: Mitsuba's area lights
  emit along the face normal (v1 - v0) x (v2 - v0), the same side (checked below);
- box pixel filter; vkrt max depth 64 (bounces) = Mitsuba max_depth 65 (path vertices);
- glTF's Beer-Lambert: transmittance over d is attenuationColor^(d / attenuationDistance), so the
  medium's sigma_t = -ln(attenuationColor) / attenuationDistance, albedo 0.

    bash scripts/mitsuba/setup.sh /tmp/mitsuba-venv
    /tmp/mitsuba-venv/bin/python scripts/mitsuba/glass_reference.py [--spp-per-half 16384] [--png PREVIEW.png]
"""

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]

WIDTH, HEIGHT = 64, 48
YFOV_DEGREES = 40.0
CAM_ORIGIN = (0.0, 1.2, 3.6)
CAM_TARGET = (0.0, 0.35, 0.0)
CAM_UP = (0.0, 1.0, 0.0)
VKRT_MAX_DEPTH = 64
SEED_A, SEED_B = 1_000_003, 2_000_029  # each chunk k of a half uses seed + k

LIGHT_STRENGTH = 12.0
IOR = 1.5
ALBEDO_GREY = [0.6, 0.6, 0.6]
SPHERE_RADIUS = 0.45
SPHERE_SEGMENTS, SPHERE_RINGS = 40, 20
SLAB_ATTENUATION_COLOR = [0.9, 0.35, 0.15]
SLAB_ATTENUATION_DISTANCE = 0.2


# ---------------------------------------------------------------------------------------------
# Geometry: every mesh a (positions float32 [V,3], indices uint32 [F,3]) pair in world space,
# counter-clockwise seen from the side its normal points to.


def face_normals(pos, idx):
    a, b, c = pos[idx[:, 0]], pos[idx[:, 1]], pos[idx[:, 2]]
    return np.cross(b - a, c - a)


def quad(corners, normal):
    """A rectangle from its 4 corners in order around it, wound CCW seen from `normal`'s side."""
    pos = np.array(corners, dtype=np.float32)
    idx = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.uint32)
    if np.dot(face_normals(pos, idx)[0], normal) < 0:
        idx = idx[:, ::-1].copy()
    n = face_normals(pos, idx)
    assert np.all(n @ np.asarray(normal, dtype=np.float32) > 0), "quad winding"
    return pos, idx


def merge(*meshes):
    pos, idx, base = [], [], 0
    for p, i in meshes:
        pos.append(p)
        idx.append(i + base)
        base += len(p)
    return np.concatenate(pos).astype(np.float32), np.concatenate(idx).astype(np.uint32)


def orient_outward(pos, idx, center):
    """Flips the triangles of a convex closed mesh so that every face normal points away from
    `center` (CCW seen from outside), then checks it."""
    cen = pos[idx].mean(axis=1)
    flip = np.einsum("ij,ij->i", face_normals(pos, idx), cen - center) < 0
    idx = idx.copy()
    idx[flip] = idx[flip][:, ::-1]
    n = face_normals(pos, idx)
    assert np.all(np.einsum("ij,ij->i", n, cen - center) > 0), "outward winding"
    return pos, idx


def uv_sphere(center, radius, segments, rings):
    center = np.asarray(center, dtype=np.float64)
    verts = [center + [0.0, radius, 0.0]]
    for i in range(1, rings):
        theta = math.pi * i / rings
        for j in range(segments):
            phi = 2.0 * math.pi * j / segments
            verts.append(
                center
                + radius * np.array([math.sin(theta) * math.cos(phi), math.cos(theta), math.sin(theta) * math.sin(phi)])
            )
    verts.append(center - [0.0, radius, 0.0])
    south = len(verts) - 1

    def ring(i, j):  # i in 1..rings-1
        return 1 + (i - 1) * segments + (j % segments)

    tris = []
    for j in range(segments):
        tris.append([0, ring(1, j), ring(1, j + 1)])
        tris.append([south, ring(rings - 1, j + 1), ring(rings - 1, j)])
    for i in range(1, rings - 1):
        for j in range(segments):
            a, b = ring(i, j), ring(i, j + 1)
            c, d = ring(i + 1, j), ring(i + 1, j + 1)
            tris.append([a, c, d])
            tris.append([a, d, b])
    pos = np.array(verts, dtype=np.float32)
    return orient_outward(pos, np.array(tris, dtype=np.uint32), center)


def box(center, half):
    c, h = np.asarray(center, dtype=np.float64), np.asarray(half, dtype=np.float64)
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=np.float64)
    pos = (c + corners * h).astype(np.float32)
    # corner index = 4*(x>0) + 2*(y>0) + (z>0)
    faces = [
        (0, 1, 3, 2),  # -x
        (4, 6, 7, 5),  # +x
        (0, 4, 5, 1),  # -y
        (2, 3, 7, 6),  # +y
        (0, 2, 6, 4),  # -z
        (1, 5, 7, 3),  # +z
    ]
    tris = []
    for a, b, cc, d in faces:
        tris += [[a, b, cc], [a, cc, d]]
    return orient_outward(pos, np.array(tris, dtype=np.uint32), c)


SPHERE_SMOOTH_CENTER = (-1.0, SPHERE_RADIUS + 0.01, 0.0)
SPHERE_ROUGH_CENTER = (1.0, SPHERE_RADIUS + 0.01, 0.0)
SLAB_CENTER, SLAB_HALF = (0.0, 0.26, 0.0), (0.4, 0.25, 0.125)  # 0.8 x 0.5 x 0.25 m, 1 cm above the floor
LIGHT_Y, LIGHT_X, LIGHT_Z = 2.4, (-1.0, 1.0), (-0.6, 0.6)


def scene_objects():
    """(name, (positions, indices), material) for every mesh, in the glTF's order."""
    up, down = (0, 1, 0), (0, -1, 0)
    floor = quad([(-3, 0, -2), (3, 0, -2), (3, 0, 2.5), (-3, 0, 2.5)], up)
    wall = quad([(-3, 0, -2), (3, 0, -2), (3, 3, -2), (-3, 3, -2)], (0, 0, 1))
    y1, y2 = 0.001, 0.002  # strips 1 mm above the floor; the blue ones cross the others 1 mm higher
    red = quad([(-2.6, y1, -0.75), (2.6, y1, -0.75), (2.6, y1, -0.55), (-2.6, y1, -0.55)], up)
    green = quad([(-2.6, y1, -1.35), (2.6, y1, -1.35), (2.6, y1, -1.15), (-2.6, y1, -1.15)], up)
    blue = merge(
        quad([(-1.08, y2, -1.8), (-0.92, y2, -1.8), (-0.92, y2, 1.6), (-1.08, y2, 1.6)], up),
        quad([(0.92, y2, -1.8), (1.08, y2, -1.8), (1.08, y2, 1.6), (0.92, y2, 1.6)], up),
    )
    (x0, x1), (z0, z1) = LIGHT_X, LIGHT_Z
    light = quad([(x0, LIGHT_Y, z0), (x1, LIGHT_Y, z0), (x1, LIGHT_Y, z1), (x0, LIGHT_Y, z1)], down)
    return [
        ("floor", floor, "grey"),
        ("back_wall", wall, "grey"),
        ("strip_red", red, "red"),
        ("strip_green", green, "green"),
        ("strips_blue", blue, "blue"),
        ("light", light, "light"),
        ("glass_sphere_smooth", uv_sphere(SPHERE_SMOOTH_CENTER, SPHERE_RADIUS, SPHERE_SEGMENTS, SPHERE_RINGS), "glass_smooth"),
        ("glass_sphere_rough", uv_sphere(SPHERE_ROUGH_CENTER, SPHERE_RADIUS, SPHERE_SEGMENTS, SPHERE_RINGS), "glass_rough"),
        ("glass_slab_orange", box(SLAB_CENTER, SLAB_HALF), "glass_orange"),
    ]


# ---------------------------------------------------------------------------------------------
# Materials, as glTF writes them; Mitsuba's are derived from the same dictionaries.


def lambert(rgb):
    return {
        "pbrMetallicRoughness": {"baseColorFactor": rgb + [1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0},
        "extensions": {"KHR_materials_specular": {"specularFactor": 0.0}},
    }


def glass(roughness, volume):
    return {
        "pbrMetallicRoughness": {
            "baseColorFactor": [1.0, 1.0, 1.0, 1.0],
            "metallicFactor": 0.0,
            "roughnessFactor": roughness,
        },
        "extensions": {
            "KHR_materials_transmission": {"transmissionFactor": 1.0},
            "KHR_materials_ior": {"ior": IOR},
            "KHR_materials_volume": volume,
        },
    }


MATERIALS = {
    "grey": lambert(ALBEDO_GREY),
    "red": lambert([0.7, 0.1, 0.08]),
    "green": lambert([0.1, 0.55, 0.12]),
    "blue": lambert([0.1, 0.2, 0.7]),
    "light": {
        "pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0},
        "emissiveFactor": [1.0, 1.0, 1.0],
        "extensions": {
            "KHR_materials_emissive_strength": {"emissiveStrength": LIGHT_STRENGTH},
            "KHR_materials_specular": {"specularFactor": 0.0},
        },
    },
    # attenuationDistance absent: infinite (no absorption)
    "glass_smooth": glass(0.0, {"thicknessFactor": 1.0}),
    "glass_rough": glass(0.5, {"thicknessFactor": 1.0}),
    "glass_orange": glass(
        0.0,
        {
            "thicknessFactor": 0.25,
            "attenuationColor": SLAB_ATTENUATION_COLOR,
            "attenuationDistance": SLAB_ATTENUATION_DISTANCE,
        },
    ),
}


# ---------------------------------------------------------------------------------------------
# glTF


def normalize(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def camera_matrix(origin=CAM_ORIGIN, target=CAM_TARGET, up=CAM_UP):
    """Camera-to-world, glTF convention (the camera looks down local -Z, +Y up), column-major."""
    o = np.asarray(origin, dtype=np.float64)
    f = normalize(np.subtract(target, origin))
    r = normalize(np.cross(f, up))
    u = np.cross(r, f)
    m = np.identity(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = r, u, -f, o
    return [float(x) for x in m.T.reshape(-1)]  # column-major


GLASS_EXTENSIONS = [
    "KHR_materials_transmission",
    "KHR_materials_volume",
    "KHR_materials_ior",
    "KHR_materials_specular",
    "KHR_materials_emissive_strength",
]


def write_gltf(objects, folder, name="glass", materials=None, extensions=None, camera=None,
               generator="vkrt scripts/mitsuba/glass_reference.py"):
    """name.gltf + name.bin in `folder`. An object may carry a fourth element, a dict of extra
    float32 vertex attributes (NORMAL, TANGENT, TEXCOORD_0) by glTF name. `camera`: (origin,
    target, up, yfov degrees, aspect)."""
    materials = MATERIALS if materials is None else materials
    extensions = GLASS_EXTENSIONS if extensions is None else extensions
    origin, target, up, yfov, aspect = camera or (CAM_ORIGIN, CAM_TARGET, CAM_UP, YFOV_DEGREES, WIDTH / HEIGHT)
    folder.mkdir(parents=True, exist_ok=True)
    blob = bytearray()
    views, accessors, meshes, nodes = [], [], [], []
    names = list(materials)

    def add_view(data, target):
        assert len(blob) % 4 == 0
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data), "target": target})
        blob.extend(data)
        return len(views) - 1

    for obj in objects:
        mesh_name, (pos, idx), material = obj[:3]
        extra = obj[3] if len(obj) > 3 else {}
        pos_le = np.ascontiguousarray(pos, dtype="<f4")
        idx_le = np.ascontiguousarray(idx, dtype="<u4")
        v = add_view(pos_le.tobytes(), 34962)
        accessors.append({
            "bufferView": v, "componentType": 5126, "count": int(len(pos)), "type": "VEC3",
            "min": [float(x) for x in pos.min(axis=0)], "max": [float(x) for x in pos.max(axis=0)],
        })
        a_pos = len(accessors) - 1
        attributes = {"POSITION": a_pos}
        for attr, data in extra.items():
            data = np.ascontiguousarray(data, dtype="<f4")
            v = add_view(data.tobytes(), 34962)
            accessors.append({"bufferView": v, "componentType": 5126, "count": int(len(data)),
                              "type": f"VEC{data.shape[1]}"})
            attributes[attr] = len(accessors) - 1
        v = add_view(idx_le.tobytes(), 34963)
        accessors.append({
            "bufferView": v, "componentType": 5125, "count": int(idx.size), "type": "SCALAR",
            "min": [int(idx.min())], "max": [int(idx.max())],
        })
        a_idx = len(accessors) - 1
        meshes.append({
            "name": mesh_name,
            "primitives": [{"attributes": attributes, "indices": a_idx,
                            "material": names.index(material), "mode": 4}],
        })
        nodes.append({"name": mesh_name, "mesh": len(meshes) - 1})

    nodes.append({"name": "camera", "camera": 0, "matrix": camera_matrix(origin, target, up)})
    gltf = {
        "asset": {"version": "2.0", "generator": generator},
        "extensionsUsed": extensions,
        "scene": 0,
        "scenes": [{"name": name, "nodes": list(range(len(nodes)))}],
        "nodes": nodes,
        "cameras": [{
            "name": "camera",
            "type": "perspective",
            "perspective": {"yfov": math.radians(yfov), "aspectRatio": aspect, "znear": 0.01},
        }],
        "meshes": meshes,
        "materials": [dict({"name": n}, **materials[n]) for n in names],
        "buffers": [{"uri": f"{name}.bin", "byteLength": len(blob)}],
        "bufferViews": views,
        "accessors": accessors,
    }
    (folder / f"{name}.bin").write_bytes(bytes(blob))
    (folder / f"{name}.gltf").write_text(json.dumps(gltf, indent=1) + "\n")
    return gltf


# ---------------------------------------------------------------------------------------------
# Mitsuba


def mitsuba_bsdf(mi, material):
    m = MATERIALS[material]
    pbr, ext = m["pbrMetallicRoughness"], m.get("extensions", {})
    if "KHR_materials_transmission" in ext:
        ior = ext["KHR_materials_ior"]["ior"]
        roughness = pbr["roughnessFactor"]
        if roughness == 0.0:
            return {"type": "dielectric", "int_ior": ior, "ext_ior": 1.0}
        return {
            "type": "roughdielectric",
            "distribution": "ggx",
            "alpha": roughness * roughness,
            "int_ior": ior,
            "ext_ior": 1.0,
            "sample_visible": True,
        }
    rgb = pbr["baseColorFactor"][:3]
    return {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": rgb}}}


def mitsuba_medium(mi, material):
    vol = MATERIALS[material].get("extensions", {}).get("KHR_materials_volume", {})
    if "attenuationDistance" not in vol:
        return None
    color = np.asarray(vol.get("attenuationColor", [1.0, 1.0, 1.0]), dtype=np.float64)
    sigma_t = -np.log(color) / vol["attenuationDistance"]
    # Mitsuba's rgb values must lie in [0, 1] (SRGBReflectanceSpectrum): the largest channel
    # goes into `scale`, the medium's multiplier of sigma_t (exact in an RGB variant).
    scale = float(sigma_t.max())
    return {
        "type": "homogeneous",
        "albedo": {"type": "rgb", "value": [0.0, 0.0, 0.0]},
        "sigma_t": {"type": "rgb", "value": (sigma_t / scale).tolist()},
        "scale": scale,
    }


def mitsuba_mesh(mi, name, pos, idx, material):
    import drjit as dr

    props = mi.Properties()
    props["face_normals"] = True
    props["bsdf"] = mi.load_dict(mitsuba_bsdf(mi, material))
    medium = mitsuba_medium(mi, material)
    if medium is not None:
        props["interior"] = mi.load_dict(medium)
    m = MATERIALS[material]
    if "emissiveFactor" in m:
        strength = m["extensions"]["KHR_materials_emissive_strength"]["emissiveStrength"]
        radiance = [strength * c for c in m["emissiveFactor"]]
        props["emitter"] = mi.load_dict({"type": "area", "radiance": {"type": "rgb", "value": radiance}})
    mesh = mi.Mesh(name, len(pos), len(idx), props=props, has_vertex_normals=False, has_vertex_texcoords=False)
    params = mi.traverse(mesh)
    params["vertex_positions"] = dr.ravel(mi.TensorXf(np.asarray(pos, dtype=np.float32)))
    params["faces"] = dr.ravel(mi.TensorXu(np.asarray(idx, dtype=np.uint32)))
    params.update()
    return mesh


def mitsuba_scene(mi, objects, integrator="volpath"):
    scene = {
        "type": "scene",
        # vkrt's max depth counts bounces (0: emission only); Mitsuba's counts path vertices.
        # Russian roulette: Mitsuba's default (rr_depth 5).
        "integrator": {"type": integrator, "max_depth": VKRT_MAX_DEPTH + 1},
        "sensor": {
            "type": "perspective",
            "fov": YFOV_DEGREES,
            "fov_axis": "y",
            "near_clip": 0.01,
            "to_world": mi.ScalarTransform4f().look_at(origin=CAM_ORIGIN, target=CAM_TARGET, up=CAM_UP),
            "film": {
                "type": "hdrfilm",
                "width": WIDTH,
                "height": HEIGHT,
                "rfilter": {"type": "box"},
                "pixel_format": "rgb",
            },
            "sampler": {"type": "independent", "sample_count": 1},
        },
    }
    for name, (pos, idx), material in objects:
        scene[name] = mitsuba_mesh(mi, name, pos, idx, material)
    return mi.load_dict(scene)


def check_light_side(mi, scene, objects):
    """The light's emitting side (Mitsuba: along its face normal) is the glTF front face (CCW)."""
    import drjit as dr

    for shape in scene.shapes():
        if shape.emitter() is None:
            continue
        pos, idx = next(o[1] for o in objects if o[0] == shape.id())
        n_gltf = normalize(face_normals(pos, idx)[0])
        n_mi = np.array(shape.face_normal(mi.UInt32(0))).reshape(-1)
        assert np.dot(n_gltf, n_mi) > 0.999, (shape.id(), n_gltf, n_mi)
        assert n_gltf[1] < -0.999, "the light faces down"
        # Emission is seen from below and not from above.
        si = dr.zeros(mi.SurfaceInteraction3f)
        si.n = mi.Normal3f(*[float(x) for x in n_mi])
        si.sh_frame = mi.Frame3f(si.n)
        si.wi = mi.Vector3f(0, 0, 1)  # local frame: along the normal
        below = np.array(shape.emitter().eval(si)).reshape(-1)
        si.wi = mi.Vector3f(0, 0, -1)
        above = np.array(shape.emitter().eval(si)).reshape(-1)
        assert below.max() > 0 and above.max() == 0, (below, above)


def render_half(mi, scene, spp, chunk, seed):
    """Mean of ceil(spp / chunk) renders with seeds seed, seed + 1, ... (bounded memory)."""
    total = np.zeros((HEIGHT, WIDTH, 3), dtype=np.float64)
    done, k, start = 0, 0, time.perf_counter()
    while done < spp:
        n = min(chunk, spp - done)
        img = np.array(mi.render(scene, spp=n, seed=seed + k), dtype=np.float64)[:, :, :3]
        total += img * n
        done += n
        k += 1
    return total / spp, time.perf_counter() - start


def write_exr(path, rgb, attributes):
    import OpenEXR

    rgba = np.ones((HEIGHT, WIDTH, 4), dtype=np.float32)
    rgba[:, :, :3] = rgb
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    header.update(attributes)
    with OpenEXR.File(header, {"RGBA": rgba}) as f:
        f.write(str(path))


def write_png(mi, path, rgb, scale=4):
    """Preview: clamp to [0, 1], sRGB gamma, nearest-neighbour upscale."""
    c = np.clip(rgb, 0.0, 1.0)
    c = np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055)
    c = np.repeat(np.repeat(c, scale, axis=0), scale, axis=1)
    u8 = np.ascontiguousarray(np.round(c * 255.0).astype(np.uint8))
    mi.Bitmap(u8, pixel_format=mi.Bitmap.PixelFormat.RGB).write(str(path))


def set_variant(mi, variant):
    try:
        mi.set_variant(variant)
    except Exception as e:  # noqa: BLE001
        print(f"variant {variant} failed ({e}); using scalar_rgb")
        mi.set_variant("scalar_rgb")


def render_halves(mi, scene, out, spp, chunk, seeds, integrator):
    """Two independent halves of `spp` each (seeds[0] + k, seeds[1] + k for chunk k), written as
    mitsuba_half_a.exr and mitsuba_half_b.exr in `out`; returns them and their times."""
    mi.render(scene, spp=4, seed=7)  # warm-up: kernels compiled and cached
    a, ta = render_half(mi, scene, spp, chunk, seeds[0])
    b, tb = render_half(mi, scene, spp, chunk, seeds[1])
    for name, img, seed in [("mitsuba_half_a.exr", a, seeds[0]), ("mitsuba_half_b.exr", b, seeds[1])]:
        write_exr(out / name, img, {
            "mitsuba.version": mi.__version__,
            "mitsuba.variant": mi.variant(),
            "mitsuba.integrator": integrator,
            "mitsuba.spp": str(spp),
            "mitsuba.seed": f"{seed} + chunk index, {chunk} spp per chunk",
        })
    return a, b, ta, tb


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, default=ROOT / "tests/data/glass")
    p.add_argument("--spp-per-half", type=int, default=16384)
    p.add_argument("--chunk", type=int, default=512, help="spp per mi.render call (bounds memory)")
    p.add_argument("--variant", default="llvm_ad_rgb", help="falls back to scalar_rgb if unavailable")
    p.add_argument("--integrator", default="volpath", choices=["volpath", "volpathmis"],
                   help="volpathmis: the same estimate with spectral MIS in the slab (about 1.8x less noise)")
    p.add_argument("--gltf-only", action="store_true", help="write the glTF and stop")
    p.add_argument("--png", type=Path, help="also write a tonemapped preview of the halves' mean")
    args = p.parse_args()

    objects = scene_objects()
    gltf = write_gltf(objects, args.out)
    tris = sum(len(i) for _, (_, i), _ in objects)
    print(f"wrote {args.out / 'glass.gltf'} and glass.bin ({gltf['buffers'][0]['byteLength']} bytes, {tris} triangles)")
    if args.gltf_only:
        return

    import mitsuba as mi

    set_variant(mi, args.variant)
    scene = mitsuba_scene(mi, objects, args.integrator)
    check_light_side(mi, scene, objects)
    a, b, ta, tb = render_halves(mi, scene, args.out, args.spp_per_half, args.chunk, (SEED_A, SEED_B),
                                 f"{args.integrator} max_depth {VKRT_MAX_DEPTH + 1}")
    mean = 0.5 * (a + b)
    var = (a - b) ** 2 / 4.0
    own = float(np.mean(var / (mean * mean + 1e-2)))
    print(f"Mitsuba {mi.__version__} {mi.variant()} {args.integrator}, {WIDTH}x{HEIGHT}, {args.spp_per_half} spp per half "
          f"({2 * args.spp_per_half} in all), half a {ta:.1f} s, half b {tb:.1f} s")
    print(f"mean RGB {mean.reshape(-1, 3).mean(axis=0).round(5).tolist()}; "
          f"half a {a.reshape(-1, 3).mean(axis=0).round(5).tolist()}, half b {b.reshape(-1, 3).mean(axis=0).round(5).tolist()}; "
          f"own relMSE of the mean {own:.3e}")
    if args.png:
        args.png.parent.mkdir(parents=True, exist_ok=True)
        write_png(mi, args.png, mean)
        print(f"preview {args.png}")


if __name__ == "__main__":
    main()
