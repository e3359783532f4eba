#!/usr/bin/env python3
"""The fit behind sheen_albedo_bound() in shaders_glsl/lib/bsdf_sheen.glsl.

Computes the directional albedo E(cos_o) of the sheen lobe (Charlie D, Estevez and Kulla's fitted
Lambda raised to the lower bound c tan - 1/2, height-correlated G2; colour 1) by quadrature over
21 roughnesses and 35 view angles, fits a degree 7 x 4 polynomial in w = 2 r / (r + sqrt(cos_o)) - 1
and 2 r - 1 (r = sqrt(alpha), alpha = max(roughness^2, 1e-3)) by least squares, and prints the GLSL
body with the margin that puts it above every tabulated value. tests/sheen_bsdf.rs checks the
result against its own quadrature on another grid.

    /tmp/mitsuba-venv/bin/python scripts/sheen_albedo_fit.py     (numpy; about 2.5 minutes)
"""

from math import exp, lgamma, pi, sqrt

import numpy as np

P0 = [25.3245, 3.32435, 0.16801, -1.27393, -4.85967]  # Estevez and Kulla, alpha = 0
P1 = [21.5473, 3.82987, 0.19823, -1.97760, -4.32054]  # alpha = 1
ALPHA_MIN = 1e-3


def charlie_d(cos_h, a):
    sin2 = np.clip(1 - cos_h**2, 0, 1)
    return (2 + 1 / a) * sin2 ** (0.5 / a) / (2 * np.pi)


def fit_l(x, a):
    t = (1 - a) ** 2
    p = [p1 + (p0 - p1) * t for p0, p1 in zip(P0, P1)]
    return p[0] / (1 + p[1] * x ** p[2]) + p[3] * x + p[4]


def slope(a):
    k = 1 / a
    n = k + 2
    return (2 + k) / pi * sqrt(pi) / 2 * exp(lgamma((n + 1) / 2) - lgamma(n / 2 + 1))


def lam(c, a):
    c = np.clip(c, 1e-9, 1)
    fit = np.where(c < 0.5, np.exp(fit_l(c, a)), np.exp(2 * fit_l(0.5, a) - fit_l(1 - c, a)))
    return np.maximum(fit, slope(a) * np.sqrt(1 - c * c) / c - 0.5)


def albedo(mu, a, n=600):
    wo = np.array([np.sqrt(1 - mu * mu), 0, mu])
    s = (np.arange(n) + 0.5) / n
    th = np.pi / 2 * (1 - s * s)  # refined towards the horizon
    dth = np.pi / 2 * 2 * s / n
    ph = (np.arange(2 * n) + 0.5) / (2 * n) * 2 * np.pi
    T, P = np.meshgrid(th, ph, indexing="ij")
    DT, _ = np.meshgrid(dth, ph, indexing="ij")
    wi = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1)
    h = wi + wo
    h /= np.linalg.norm(h, axis=-1, keepdims=True)
    g2 = 1 / (1 + lam(mu, a) + lam(wi[..., 2], a))
    f_cos = charlie_d(h[..., 2], a) * g2 / (4 * mu)
    return float((f_cos * np.sin(T) * DT * (2 * np.pi / (2 * n))).sum())


def main():
    rs = np.linspace(0, 1, 21)
    mus = np.concatenate([np.geomspace(1e-3, 0.05, 15), np.linspace(0.07, 1, 20)])
    table = np.array([[albedo(mu, max(r * r, ALPHA_MIN)) for mu in mus] for r in rs])
    R, M = np.meshgrid(rs, mus, indexing="ij")
    rc = np.sqrt(np.maximum(R * R, ALPHA_MIN))
    w = 2 * rc / (rc + np.sqrt(M)) - 1
    x = 2 * rc - 1
    DW, DR = 7, 4
    cols, idx = [], []
    for i in range(DW + 1):
        for j in range(DR + 1):
            cols.append(w**i * x**j)
            idx.append((i, j))
    B = np.stack(cols, -1).reshape(-1, len(cols))
    c, *_ = np.linalg.lstsq(B, table.reshape(-1), rcond=None)
    c = np.float32(c).astype(np.float64)
    fitted = (B @ c).reshape(table.shape)
    margin = np.ceil((table - fitted).max() * 1000 + 5) / 1000
    print(f"albedo at most {table.max():.4f}; fit below it by {(table - fitted).max():.4f}, above by "
          f"{(fitted - table).max():.4f}; margin {margin:.3f}, then above by at most "
          f"{(np.clip(fitted + margin, 0, 1) - table).max():.4f}")
    C = dict(zip(idx, c))
    print(f"const float SHEEN_ALBEDO_MARGIN = {margin:.3f};")
    for i in range(DW + 1):
        s = f"{C[(i, DR)]:.8e}"
        for j in range(DR - 1, -1, -1):
            s = f"{s} * rc + {C[(i, j)]:.8e}" if j == DR - 1 else f"({s}) * rc + {C[(i, j)]:.8e}"
        print(f"    float c{i} = {s};")
    h = f"c{DW}"
    for i in range(DW - 1, -1, -1):
        h = f"{h} * w + c{i}" if i == DW - 1 else f"({h}) * w + c{i}"
    print(f"    return clamp({h} + SHEEN_ALBEDO_MARGIN, 0.0, 1.0);")


if __name__ == "__main__":
    main()
