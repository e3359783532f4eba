#!/usr/bin/env python3
"""Adaptive sampling against uniform sampling at equal time: per-pixel relMSE of each.

Both renders get the same --time-limit and more samples than fit in it, so each renders for the
same wall time; the adaptive one spends it where pixels have not converged. The reference is vkrt's
own, at --reference-spp in two halves of different seeds (independent sampler), whose noise is
estimated from the halves' difference and taken away, as scripts/mitsuba/compare.py does.

    python3 scripts/adaptive_compare.py --vkrt target/release/vkrt --scene cornell \\
        --seconds 20 --threshold 0.02 [--repeat 2] [--reference-cache FILE.npz]

Needs numpy and OpenEXR (scripts/mitsuba/setup.sh's venv has both).
"""

import argparse
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

EPSILON = 1e-2


def read_exr(path):
    import OpenEXR

    channels = OpenEXR.File(str(path)).channels()
    rgb = np.array(channels["RGBA"].pixels)[:, :, :3].astype(np.float64)
    n = np.array(channels["state.N"].pixels).astype(np.float64)
    return rgb, n


def render(args, extra, out):
    cmd = [args.vkrt, "render", args.scene, "--width", str(args.width), "--height", str(args.height),
           "-o", str(out)] + extra
    run = subprocess.run(cmd, capture_output=True, text=True)
    if run.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{run.stderr}{run.stdout}")
    m = re.search(r" spp in ([0-9.]+) s", run.stdout + run.stderr)
    return read_exr(out), float(m.group(1)) if m else float("nan")


def relmse(image, ref_mean, ref_var):
    w = 1.0 / (ref_mean * ref_mean + EPSILON)
    return float(np.mean(((image - ref_mean) ** 2 - ref_var) * w))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--vkrt", required=True)
    p.add_argument("--scene", default="cornell")
    p.add_argument("--width", type=int, default=256)
    p.add_argument("--height", type=int, default=256)
    p.add_argument("--seconds", type=float, default=20.0, help="each render's --time-limit")
    p.add_argument("--threshold", type=float, action="append",
                   help="--noise-threshold (repeat for several); default 0.02")
    p.add_argument("--min-spp", type=int, default=16)
    p.add_argument("--sampler", default="sobol")
    p.add_argument("--reference-spp", type=int, default=2048)
    p.add_argument("--reference-cache", help=".npz holding the reference halves between runs")
    p.add_argument("--repeat", type=int, default=1)
    args = p.parse_args()
    thresholds = args.threshold or [0.02]
    tmp = Path(tempfile.mkdtemp(prefix="vkrt-adaptive-"))

    key = f"{args.scene} {args.width}x{args.height} {args.reference_spp}"
    cache = Path(args.reference_cache) if args.reference_cache else None
    if cache and cache.exists() and str(np.load(cache)["key"]) == key:
        a, b = np.load(cache)["a"], np.load(cache)["b"]
    else:
        half = args.reference_spp // 2
        (a, _), _ = render(args, ["--spp", str(half), "--sampler", "independent", "--seed", "101"], tmp / "a.exr")
        (b, _), _ = render(args, ["--spp", str(half), "--sampler", "independent", "--seed", "202"], tmp / "b.exr")
        if cache:
            np.savez(cache, key=key, a=a, b=b)
    ref_mean = 0.5 * (a + b)
    ref_var = (a - b) ** 2 / 4.0

    many = "1000000"
    base = ["--spp", many, "--time-limit", str(args.seconds), "--sampler", args.sampler]
    contenders = [("uniform", base)]
    for t in thresholds:
        contenders.append((f"adaptive T={t}", base + ["--noise-threshold", str(t), "--min-spp", str(args.min_spp)]))
    results = {name: [] for name, _ in contenders}
    for k in range(args.repeat):
        for name, extra in contenders:
            (image, n), seconds = render(args, extra + ["--seed", str(k)], tmp / f"{k}.exr")
            results[name].append((relmse(image, ref_mean, ref_var), seconds, float(n.mean()), float(n.max())))

    print(f"scene {args.scene}, {args.width}x{args.height}, --time-limit {args.seconds} s each, "
          f"{args.sampler} sampler, reference {args.reference_spp} spp (independent), {args.repeat} run(s)")
    print("| sampling | render time (s) | mean spp | max spp | relMSE | uniform's relMSE / this |")
    print("|---|---|---|---|---|---|")
    uniform = statistics.mean(r[0] for r in results["uniform"])
    for name, _ in contenders:
        rs = results[name]
        e = statistics.mean(r[0] for r in rs)
        print(f"| {name} | {statistics.median(r[1] for r in rs):.1f} | {statistics.mean(r[2] for r in rs):.0f} | "
              f"{max(r[3] for r in rs):.0f} | {e:.4e} | {uniform / e:.2f} |")


if __name__ == "__main__":
    main()
