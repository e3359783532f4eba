#!/usr/bin/env python3
"""vkrt against Mitsuba 3 on the same scene, at equal resolution and samples per pixel.

The scene comes from `vkrt export` (world-space OBJ files and scene.json), so both renderers
trace the same triangles through the same camera: Lambertian surfaces shaded on both faces (as
vkrt shades them) and one-sided area lights. Both are unbiased. The reference is Mitsuba's, at
--reference-spp in two independent halves; each image's relMSE has the reference's own noise
(estimated from the halves' difference) taken away, as `vkrt bench --samplers` does.

Times are render times only: Mitsuba's after a warm-up render (its kernels compiled and cached),
vkrt's as `vkrt render` reports them (after device start-up and pipeline builds). Each is the
median of --repeat runs, alternating the renderers, so both see the same machine.

    python3 scripts/mitsuba/compare.py --vkrt target/release/vkrt [--vkrt-before OLD_BINARY]

Needs `pip install mitsuba==3.9.1 numpy OpenEXR` and Debian's libllvm19 (scripts/mitsuba/setup.sh).
"""

import argparse
import json
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

EPSILON = 1e-2


def mitsuba_scene(mi, desc, folder, spp):
    cam = desc["camera"]
    scene = {
        "type": "scene",
        # vkrt's max depth counts bounces (0: emission only); Mitsuba's counts path vertices.
        "integrator": {"type": "path", "max_depth": 33},
        "sensor": {
            "type": "perspective",
            "fov": cam["yfov_degrees"],
            "fov_axis": "y",
            "to_world": mi.ScalarTransform4f().look_at(
                origin=cam["origin"], target=cam["target"], up=cam["up"]
            ),
            "film": {
                "type": "hdrfilm",
                "width": desc["width"],
                "height": desc["height"],
                "rfilter": {"type": "box"},
                "pixel_format": "rgb",
            },
            "sampler": {"type": "independent", "sample_count": spp},
        },
    }
    for i, shape in enumerate(desc["shapes"]):
        s = {
            "type": "obj",
            "filename": str(folder / shape["file"]),
            "face_normals": True,
            "bsdf": {
                "type": "twosided",
                "bsdf": {
                    "type": "diffuse",
                    "reflectance": {"type": "rgb", "value": shape["base_color"]},
                },
            },
        }
        if max(shape["emission"]) > 0:
            s["emitter"] = {"type": "area", "radiance": {"type": "rgb", "value": shape["emission"]}}
        scene[f"shape_{i}"] = s
    if desc["environment"] is not None:
        scene["environment"] = {
            "type": "constant",
            "radiance": {"type": "rgb", "value": desc["environment"]},
        }
    return mi.load_dict(scene)


def render_mitsuba(mi, scene, spp, seed):
    start = time.perf_counter()
    image = np.array(mi.render(scene, spp=spp, seed=seed))
    return image[:, :, :3].astype(np.float64), time.perf_counter() - start


def read_exr(path):
    import OpenEXR

    return np.array(OpenEXR.File(str(path)).channels()["RGBA"].pixels)[:, :, :3].astype(np.float64)


def render_vkrt(binary, scene, args, sampler, seed, out):
    cmd = [
        binary, "render", scene, "--width", str(args.width), "--height", str(args.height),
        "--spp", str(args.spp), "--seed", str(seed), "-o", str(out),
    ]
    if sampler:
        cmd += ["--sampler", sampler]
    run = subprocess.run(cmd, capture_output=True, text=True)
    if run.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{run.stderr}")
    m = re.search(r" spp in ([0-9.]+) s", run.stderr + run.stdout)
    if not m:
        sys.exit(f"no render time in the output of {' '.join(cmd)}:\n{run.stderr}")
    return read_exr(out), float(m.group(1))


def relmse(image, ref_mean, ref_var):
    w = 1.0 / (ref_mean * ref_mean + EPSILON)
    return float(np.mean(((image - ref_mean) ** 2 - ref_var) * w))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--vkrt", required=True, help="the vkrt binary to measure")
    p.add_argument("--vkrt-before", help="another vkrt binary (an older commit) to measure alongside")
    p.add_argument("--scene", default="cornell")
    p.add_argument("--width", type=int, default=256)
    p.add_argument("--height", type=int, default=256)
    p.add_argument("--spp", type=int, default=64)
    p.add_argument("--reference-spp", type=int, default=4096)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument(
        "--reference-cache",
        help="an .npz file: the reference's two halves are read from it if it was made for the same "
        "scene, size and --reference-spp, and written to it otherwise",
    )
    args = p.parse_args()

    import mitsuba as mi

    mi.set_variant("llvm_ad_rgb")
    tmp = Path(tempfile.mkdtemp(prefix="vkrt-mitsuba-"))
    folder = tmp / "scene"
    subprocess.run(
        [args.vkrt, "export", args.scene, "--width", str(args.width), "--height", str(args.height), "-o", str(folder)],
        check=True,
    )
    desc = json.loads((folder / "scene.json").read_text())
    scene = mitsuba_scene(mi, desc, folder, args.spp)

    half = args.reference_spp // 2
    key = f"{args.scene} {args.width}x{args.height} {2 * half} spp"
    cache = Path(args.reference_cache) if args.reference_cache else None
    if cache and cache.exists() and str(np.load(cache)["key"]) == key:
        a, b = np.load(cache)["a"], np.load(cache)["b"]
    else:
        a, _ = render_mitsuba(mi, scene, half, seed=1_000_001)
        b, _ = render_mitsuba(mi, scene, half, seed=2_000_002)
        if cache:
            np.savez(cache, key=key, a=a, b=b)
    ref_mean = 0.5 * (a + b)
    ref_var = (a - b) ** 2 / 4.0
    own = float(np.mean(ref_var / (ref_mean * ref_mean + EPSILON)))
    print(f"reference: Mitsuba {mi.__version__} llvm_ad_rgb, {2 * half} spp in two halves, own relMSE {own:.3e} (taken away)")

    # (name, how to render one run)
    contenders = [("Mitsuba 3 (independent)", lambda k: render_mitsuba(mi, scene, args.spp, seed=k))]
    for label, binary in [("vkrt", args.vkrt), ("vkrt before", args.vkrt_before)]:
        if not binary:
            continue
        has_sampler = "--sampler" in subprocess.run([binary, "render", "--help"], capture_output=True, text=True).stdout
        samplers = ["sobol", "independent"] if has_sampler else [None]
        for sampler in samplers:
            name = f"{label} ({sampler or 'independent, no --sampler'})"
            out = tmp / f"{label.replace(' ', '_')}_{sampler}.exr"
            contenders.append((name, lambda k, b=binary, s=sampler, o=out: render_vkrt(b, args.scene, args, s, k, o)))

    render_mitsuba(mi, scene, args.spp, seed=7)  # warm-up: kernels compiled and cached
    times = {name: [] for name, _ in contenders}
    errors = {name: [] for name, _ in contenders}
    for k in range(args.repeat):
        for name, run in contenders:
            image, seconds = run(k)
            if image.shape != ref_mean.shape:
                sys.exit(f"{name}: image {image.shape}, reference {ref_mean.shape}")
            times[name].append(seconds)
            errors[name].append(relmse(image, ref_mean, ref_var))

    print(f"scene {desc['scene']}, {args.width}x{args.height}, {args.spp} spp, median of {args.repeat} runs")
    print("| renderer | time (s) | relMSE | efficiency 1/(t relMSE) | vs Mitsuba |")
    print("|---|---|---|---|---|")
    base = None
    for name, _ in contenders:
        t = statistics.median(times[name])
        e = statistics.mean(errors[name])
        eff = 1.0 / (t * e)
        base = base or eff
        print(f"| {name} | {t:.3f} | {e:.4e} | {eff:.2f} | {eff / base:.3f} |")


if __name__ == "__main__":
    main()
