#!/usr/bin/env python3
"""A brushed-metal scene as glTF 2.0 and its Mitsuba 3 reference render (an independent check of
vkrt's KHR_materials_anisotropy: the anisotropic GGX, its direction from TANGENT and
anisotropyRotation, and its sampling in the path tracer).

Writes tests/data/anisotropy/anisotropy.gltf + .bin and renders the same arrays with Mitsuba 3
into two independent halves, mitsuba_half_a.exr and mitsuba_half_b.exr (float32 RGBA, linear),
as scripts/mitsuba/glass_reference.py does for glass (whose geometry helpers, EXR writer and
conventions this script shares).

The scene: a floor of white brushed metal (base colour 1, metallic 1, roughness 0.3,
anisotropyStrength 0.8, anisotropyRotation 0.6 rad, TANGENT +x), a grey Lambertian back wall,
a red and a blue Lambertian box standing on the floor, and a one-sided area light facing down.

Conventions matched, beyond the glass script's:
- glTF's anisotropy direction is the tangent turned counter-clockwise by the rotation about the
  normal, t cos(r) + b sin(r) with b = cross(n, t) w: on the floor (n = +y, t = +x, w = 1)
  d = (cos r, 0, -sin r). Mitsuba's roughconductor takes alpha_u along its shading frame's s,
  the surface's dp/du: the floor's Mitsuba texture coordinates are u = p.d, v = p.e
  (e = (sin r, 0, cos r)), so dp/du = d;
- glTF's widths: alpha_t = mix(alpha, 1, strength^2) along d, alpha_b = alpha across, alpha =
  roughness^2: alpha_u = 0.6724, alpha_v = 0.09;
- a white metal (F0 = F90 = 1) reflects with Fresnel 1: Mitsuba's roughconductor with
  material "none" (a perfect mirror's Fresnel);
- Mitsuba's microfacet masking is the separable G1(wo) G1(wi); the test runs vkrt with
  VKRT_TEST_SEPARABLE_G (shaders_glsl/tests/trace_separable_g.rgen);
- vkrt max depth 8 (bounces) = Mitsuba path max_depth 9 (vertices).

    bash scripts/mitsuba/setup.sh /tmp/mitsuba-venv
    /tmp/mitsuba-venv/bin/python scripts/mitsuba/anisotropy_reference.py [--spp-per-half 16384] [--png PREVIEW.png]
"""

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import glass_reference as common  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
WIDTH, HEIGHT = common.WIDTH, common.HEIGHT
YFOV_DEGREES = 40.0
CAM_ORIGIN = (0.3, 0.9, 3.0)
CAM_TARGET = (0.0, 0.2, 0.0)
CAM_UP = (0.0, 1.0, 0.0)
VKRT_MAX_DEPTH = 8
SEED_A, SEED_B = 3_000_017, 4_000_037

ROUGHNESS = 0.3
STRENGTH = 0.8
ROTATION = 0.6
LIGHT_STRENGTH = 12.0
ALBEDO_GREY = [0.6, 0.6, 0.6]

DIRECTION = np.array([math.cos(ROTATION), 0.0, -math.sin(ROTATION)])
ACROSS = np.array([math.sin(ROTATION), 0.0, math.cos(ROTATION)])


def alphas():
    a = ROUGHNESS * ROUGHNESS
    return a + (1.0 - a) * STRENGTH * STRENGTH, a


def scene_objects():
    """(name, (positions, indices), material, extra glTF attributes) for every mesh."""
    up, down = (0, 1, 0), (0, -1, 0)
    floor = common.quad([(-3, 0, -2), (3, 0, -2), (3, 0, 2.5), (-3, 0, 2.5)], up)
    n = len(floor[0])
    floor_attributes = {
        "NORMAL": np.tile([0.0, 1.0, 0.0], (n, 1)),
        "TANGENT": np.tile([1.0, 0.0, 0.0, 1.0], (n, 1)),
    }
    wall = common.quad([(-3, 0, -2), (3, 0, -2), (3, 3, -2), (-3, 3, -2)], (0, 0, 1))
    red = common.box((-0.8, 0.3, -0.7), (0.3, 0.3, 0.3))
    blue = common.box((0.9, 0.2, -1.1), (0.25, 0.2, 0.4))
    light = common.quad([(-0.7, 1.9, -1.5), (0.7, 1.9, -1.5), (0.7, 1.9, -0.7), (-0.7, 1.9, -0.7)], down)
    return [
        ("floor", floor, "brushed", floor_attributes),
        ("back_wall", wall, "grey"),
        ("box_red", red, "red"),
        ("box_blue", blue, "blue"),
        ("light", light, "light"),
    ]


MATERIALS = {
    "brushed": {
        "pbrMetallicRoughness": {"baseColorFactor": [1.0, 1.0, 1.0, 1.0], "metallicFactor": 1.0,
                                 "roughnessFactor": ROUGHNESS},
        "extensions": {"KHR_materials_anisotropy": {"anisotropyStrength": STRENGTH,
                                                    "anisotropyRotation": ROTATION}},
    },
    "grey": common.lambert(ALBEDO_GREY),
    "red": common.lambert([0.7, 0.1, 0.08]),
    "blue": common.lambert([0.1, 0.2, 0.7]),
    "light": common.MATERIALS["light"],
}
EXTENSIONS = ["KHR_materials_anisotropy", "KHR_materials_specular", "KHR_materials_emissive_strength"]


def mitsuba_bsdf(material):
    if material == "brushed":
        au, av = alphas()
        return {"type": "roughconductor", "material": "none", "distribution": "ggx",
                "alpha_u": au, "alpha_v": av, "sample_visible": True}
    rgb = MATERIALS[material]["pbrMetallicRoughness"]["baseColorFactor"][:3]
    return {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": rgb}}}


def mitsuba_mesh(mi, name, pos, idx, material):
    import drjit as dr

    props = mi.Properties()
    props["face_normals"] = True
    props["bsdf"] = mi.load_dict(mitsuba_bsdf(material))
    m = MATERIALS[material]
    if "emissiveFactor" in m:
        strength = m["extensions"]["KHR_materials_emissive_strength"]["emissiveStrength"]
        radiance = [strength * c for c in m["emissiveFactor"]]
        props["emitter"] = mi.load_dict({"type": "area", "radiance": {"type": "rgb", "value": radiance}})
    textured = material == "brushed"
    mesh = mi.Mesh(name, len(pos), len(idx), props=props, has_vertex_normals=False,
                   has_vertex_texcoords=textured)
    params = mi.traverse(mesh)
    params["vertex_positions"] = dr.ravel(mi.TensorXf(np.asarray(pos, dtype=np.float32)))
    params["faces"] = dr.ravel(mi.TensorXu(np.asarray(idx, dtype=np.uint32)))
    if textured:
        uv = np.stack([pos @ DIRECTION, pos @ ACROSS], axis=1).astype(np.float32)
        params["vertex_texcoords"] = dr.ravel(mi.TensorXf(uv))
    params.update()
    return mesh


def check_direction(mi, scene):
    """Mitsuba's shading frame on the floor has s = the glTF anisotropy direction."""
    import drjit as dr

    ray = mi.Ray3f(mi.Point3f(0.1, 1.0, 0.3), mi.Vector3f(0.0, -1.0, 0.0))
    si = scene.ray_intersect(ray)
    assert dr.all(si.is_valid()) and abs(float(np.array(si.p).reshape(-1)[1])) < 1e-5, "the floor"
    s = np.array(si.sh_frame.s).reshape(-1)
    assert abs(abs(float(np.dot(s, DIRECTION))) - 1.0) < 1e-5, (s, DIRECTION)


def mitsuba_scene(mi, objects):
    scene = {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": VKRT_MAX_DEPTH + 1},
        "sensor": {
            "type": "perspective",
            "fov": YFOV_DEGREES,
            "fov_axis": "y",
            "near_clip": 0.01,
            "to_world": mi.ScalarTransform4f().look_at(origin=CAM_ORIGIN, target=CAM_TARGET, up=CAM_UP),
            "film": {"type": "hdrfilm", "width": WIDTH, "height": HEIGHT, "rfilter": {"type": "box"},
                     "pixel_format": "rgb"},
            "sampler": {"type": "independent", "sample_count": 1},
        },
    }
    for name, (pos, idx), material, *_ in objects:
        scene[name] = mitsuba_mesh(mi, name, pos, idx, material)
    return mi.load_dict(scene)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, default=ROOT / "tests/data/anisotropy")
    p.add_argument("--spp-per-half", type=int, default=16384)
    p.add_argument("--chunk", type=int, default=512)
    p.add_argument("--variant", default="llvm_ad_rgb")
    p.add_argument("--gltf-only", action="store_true")
    p.add_argument("--png", type=Path)
    args = p.parse_args()

    objects = scene_objects()
    gltf = common.write_gltf(objects, args.out, name="anisotropy", materials=MATERIALS, extensions=EXTENSIONS,
                             camera=(CAM_ORIGIN, CAM_TARGET, CAM_UP, YFOV_DEGREES, WIDTH / HEIGHT),
                             generator="vkrt scripts/mitsuba/anisotropy_reference.py")
    print(f"wrote {args.out / 'anisotropy.gltf'} ({gltf['buffers'][0]['byteLength']} bytes)")
    if args.gltf_only:
        return

    import mitsuba as mi

    common.set_variant(mi, args.variant)
    scene = mitsuba_scene(mi, objects)
    common.check_light_side(mi, scene, [o[:3] for o in objects])
    check_direction(mi, scene)
    a, b, ta, tb = common.render_halves(mi, scene, args.out, args.spp_per_half, args.chunk, (SEED_A, SEED_B),
                                        f"path max_depth {VKRT_MAX_DEPTH + 1}")
    mean = 0.5 * (a + b)
    own = float(np.mean((a - b) ** 2 / 4.0 / (mean * mean + 1e-2)))
    print(f"Mitsuba {mi.__version__} {mi.variant()}, {WIDTH}x{HEIGHT}, {args.spp_per_half} spp per half, "
          f"{ta:.1f} s + {tb:.1f} s; mean RGB {mean.reshape(-1, 3).mean(axis=0).round(5).tolist()}; "
          f"own relMSE of the mean {own:.3e}")
    if args.png:
        common.write_png(mi, args.png, mean)
        print(f"preview {args.png}")


if __name__ == "__main__":
    main()
