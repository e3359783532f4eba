#!/usr/bin/env python3
"""Statistics of vkrt's EXR files, with Python's standard library alone (the GPU machine has no
OpenEXR module and no network). Reads single-part scanline files, uncompressed, ZIPS or ZIP
(what vkrt writes), channels FLOAT, HALF or UINT.

  exrstat.py header FILE             the header's attributes (strings and numbers), one a line
  exrstat.py mean FILE               per-channel mean of R,G,B and standard error over pixels,
                                     and the mean of state.N (samples per pixel) when present
  exrstat.py furnace FILE WANT [Z]   exit 1 unless the mean of R,G,B is WANT within Z (4.5)
                                     standard errors (plus 1e-5 relative), and a planted 2% bias
                                     is rejected (else: too few samples to judge)
  exrstat.py agree A B [Z]           A and B rendered with different seeds: exit 1 unless the mean
                                     of the per-pixel difference is 0 within Z standard errors
  exrstat.py same A B                count of bit-identical R,G,B values (same seed, two backends)
  exrstat.py relmse FILE REF         per-pixel relMSE mean((x - r)^2 / (r^2 + 0.01)) over R,G,B
"""
import array
import math
import struct
import sys
import zlib

TYPES = {0: ("I", 4), 1: ("e", 2), 2: ("f", 4)}


def read_header(data):
    if data[:4] != b"\x76\x2f\x31\x01":
        raise SystemExit("not an OpenEXR file")
    flags = struct.unpack_from("<I", data, 4)[0]
    if flags & 0x1200:
        raise SystemExit("tiled or multi-part EXR: not supported here")
    pos, attrs = 8, {}
    while data[pos] != 0:
        end = data.index(b"\0", pos)
        name = data[pos:end].decode()
        pos = end + 1
        end = data.index(b"\0", pos)
        kind = data[pos:end].decode()
        pos = end + 1
        size = struct.unpack_from("<i", data, pos)[0]
        pos += 4
        attrs[name] = (kind, data[pos:pos + size])
        pos += size
    return attrs, pos + 1


def channels(raw):
    out, pos = [], 0
    while raw[pos] != 0:
        end = raw.index(b"\0", pos)
        name = raw[pos:end].decode()
        ptype, _, _, xs, ys = struct.unpack_from("<iB3sii", raw, end + 1)
        if xs != 1 or ys != 1:
            raise SystemExit(f"channel {name}: subsampled, not supported")
        out.append((name, ptype))
        pos = end + 1 + 16
    return out


def value(kind, raw):
    if kind == "string":
        return raw.decode(errors="replace")
    if kind == "int":
        return struct.unpack("<i", raw)[0]
    if kind == "float":
        return struct.unpack("<f", raw)[0]
    if kind == "double":
        return struct.unpack("<d", raw)[0]
    if kind == "box2i":
        return struct.unpack("<4i", raw)
    if kind == "compression":
        return raw[0]
    return f"<{kind}, {len(raw)} bytes>"


def unzip(block, expected):
    t = bytearray(zlib.decompress(block))
    if len(t) != expected:
        raise SystemExit("bad ZIP block size")
    for i in range(1, len(t)):
        t[i] = (t[i - 1] + t[i] - 128) & 0xFF
    half = (len(t) + 1) // 2
    out = bytearray(len(t))
    out[0::2] = t[:half]
    out[1::2] = t[half:]
    return bytes(out)


def read(path):
    """(attrs, width, height, {channel: array of width*height values})"""
    with open(path, "rb") as f:
        data = f.read()
    attrs, pos = read_header(data)
    chans = channels(attrs["channels"][1])
    x0, y0, x1, y1 = value("box2i", attrs["dataWindow"][1])
    w, h = x1 - x0 + 1, y1 - y0 + 1
    comp = attrs["compression"][1][0]
    lines = {0: 1, 2: 1, 3: 16}.get(comp)
    if lines is None:
        raise SystemExit(f"compression {comp} not supported (vkrt writes ZIP)")
    nblocks = (h + lines - 1) // lines
    offsets = struct.unpack_from(f"<{nblocks}Q", data, pos)
    planes = {name: array.array(TYPES[t][0]) for name, t in chans}
    for off in offsets:
        y, size = struct.unpack_from("<ii", data, off)
        block = data[off + 8:off + 8 + size]
        n = min(lines, y1 + 1 - y)
        expected = n * w * sum(TYPES[t][1] for _, t in chans)
        if comp != 0 and size < expected:
            block = unzip(block, expected)
        p = 0
        for _ in range(n):
            for name, t in chans:
                code, bytes_ = TYPES[t]
                seg = block[p:p + w * bytes_]
                p += w * bytes_
                if code == "e":
                    planes[name].fromlist(list(struct.unpack(f"<{w}e", seg)))
                else:
                    a = array.array(code)
                    a.frombytes(seg)
                    if sys.byteorder != "little":
                        a.byteswap()
                    planes[name].extend(a)
    return attrs, w, h, planes


def mean_se(xs):
    n = len(xs)
    m = math.fsum(xs) / n
    var = math.fsum((x - m) ** 2 for x in xs) / max(n - 1, 1)
    return m, math.sqrt(var / n)


def rgb(planes):
    try:
        return [planes[c] for c in "RGB"]
    except KeyError:
        raise SystemExit(f"no R,G,B channels (has {', '.join(planes)})")


def main(argv):
    if len(argv) < 2:
        raise SystemExit(__doc__)
    cmd, args = argv[1], argv[2:]
    if cmd == "header":
        attrs, _ = read_header(open(args[0], "rb").read())
        for k, (kind, raw) in attrs.items():
            print(f"{k}: {value(kind, raw)}")
    elif cmd == "mean":
        _, w, h, planes = read(args[0])
        parts = [f"{w}x{h}"]
        for c, xs in zip("RGB", rgb(planes)):
            m, se = mean_se(xs)
            parts.append(f"{c} {m:.5f}±{se:.1e}")
        if "state.N" in planes:
            parts.append(f"spp mean {math.fsum(planes['state.N']) / (w * h):.1f}")
        print(", ".join(parts))
    elif cmd == "furnace":
        want, z = float(args[1]), float(args[2]) if len(args) > 2 else 4.5
        _, _, _, planes = read(args[0])
        ok, parts = True, []
        for c, xs in zip("RGB", rgb(planes)):
            m, se = mean_se(xs)
            tol = z * se + 1e-5 * abs(want) + 1e-7
            # A check that would also pass a 2% bias has too few samples to mean anything.
            blind = any(abs(m - want * (1 + s * 0.02)) <= tol for s in (1, -1))
            good = abs(m - want) <= tol and not blind
            ok &= good
            parts.append(f"{c} {m:.5f} ({(m - want) / max(se, 1e-30):+.1f} se)"
                         + ("" if not blind else " too few samples"))
        print(f"{'PASS' if ok else 'FAIL'}: want {want:.5f}; " + ", ".join(parts))
        return 0 if ok else 1
    elif cmd == "agree":
        z = float(args[2]) if len(args) > 2 else 4.5
        a, b = rgb(read(args[0])[3]), rgb(read(args[1])[3])
        ok, parts = True, []
        for c, xa, xb in zip("RGB", a, b):
            if len(xa) != len(xb):
                raise SystemExit("images differ in size")
            m, se = mean_se([p - q for p, q in zip(xa, xb)])
            good = abs(m) <= z * se + 1e-7
            ok &= good
            parts.append(f"{c} diff {m:+.2e} ({m / max(se, 1e-30):+.1f} se)")
        print(f"{'PASS' if ok else 'FAIL'}: " + ", ".join(parts))
        return 0 if ok else 1
    elif cmd == "same":
        a, b = rgb(read(args[0])[3]), rgb(read(args[1])[3])
        n = sum(len(x) for x in a)
        same = sum(1 for xa, xb in zip(a, b) for p, q in zip(xa, xb)
                   if struct.pack("<f", p) == struct.pack("<f", q))
        worst = max(abs(p - q) / max(abs(p), 1e-3)
                    for xa, xb in zip(a, b) for p, q in zip(xa, xb))
        print(f"{'PASS' if same == n else 'DIFF'}: {same}/{n} bit-identical, worst rel {worst:.1e}")
        return 0 if same == n else 1
    elif cmd == "relmse":
        x, r = rgb(read(args[0])[3]), rgb(read(args[1])[3])
        n = sum(len(c) for c in x)
        s = math.fsum((p - q) ** 2 / (q * q + 0.01) for cx, cr in zip(x, r) for p, q in zip(cx, cr))
        print(f"{s / n:.6g}")
    else:
        raise SystemExit(__doc__)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
