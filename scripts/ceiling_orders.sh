#!/usr/bin/env bash
# The traversal ceiling (`vkrt bench --raw-rays`, "bare Mrays/s") and the path tracer's ray rate
# with each primitive's triangles in each BLAS input order (issue 30 item 4): Morton, a
# recursive median split, the leaf order of a binned-SAH BVH, and the median split with
# area-chosen axes (the default). Orders alternate
# within each round so drifting machine load hits them alike. Then each ordering function's
# time on 1M shuffled triangles, extrapolated to 16M (an ignored unit test that prints).
#
#   scripts/ceiling_orders.sh [ROUNDS] [SPP]        (defaults 2 rounds, 16 spp)
#
# Scenes: the Cornell box, DamagedHelmet (/work/shared/assets, if present), and a generated
# 524k-triangle bumpy sphere (target/ceiling_orders/bumpy.gltf, written once by python3).
# Environment: VKRT (binary, default target/release/vkrt), BACKEND (default query), SIZE (256),
# NO_TIMING (set: skip the 1M-triangle timing, which builds the release lib tests).
set -euo pipefail
cd "$(dirname "$0")/.."

ROUNDS=${1:-2}
SPP=${2:-16}
SIZE=${SIZE:-256}
BACKEND=${BACKEND:-query}
VKRT=${VKRT:-target/release/vkrt}
OUT=target/ceiling_orders
mkdir -p "$OUT"
[ -x "$VKRT" ] || cargo build --release --bin vkrt

BUMPY=$OUT/bumpy.gltf
if [ ! -f "$BUMPY" ]; then
    python3 - "$BUMPY" <<'EOF'
import base64, json, math, struct, sys
# A UV sphere of 512 x 512 quads (524,288 triangles), radius displaced by a few sines so
# neighbouring triangles differ in size and orientation.
n = 512
pos, nrm = [], []
for j in range(n + 1):
    v = j / n
    th = math.pi * v
    for i in range(n + 1):
        u = i / n
        ph = 2 * math.pi * u
        x, y, z = math.sin(th) * math.cos(ph), math.cos(th), math.sin(th) * math.sin(ph)
        r = 1.0 + 0.08 * math.sin(13 * th) * math.sin(11 * ph) + 0.03 * math.sin(41 * th + 5 * ph)
        pos.append((r * x, r * y, r * z))
        nrm.append((x, y, z))
idx = []
for j in range(n):
    for i in range(n):
        a = j * (n + 1) + i
        b = a + n + 1
        idx += [a, b, a + 1, a + 1, b, b + 1]
pb = b"".join(struct.pack("<3f", *p) for p in pos)
nb = b"".join(struct.pack("<3f", *p) for p in nrm)
ib = struct.pack("<%dI" % len(idx), *idx)
buf = pb + nb + ib
lo = [min(p[k] for p in pos) for k in range(3)]
hi = [max(p[k] for p in pos) for k in range(3)]
gltf = {
    "asset": {"version": "2.0"},
    "scene": 0,
    "scenes": [{"nodes": [0]}],
    "nodes": [{"mesh": 0}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2, "material": 0}]}],
    "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.7, 0.7, 0.7, 1], "metallicFactor": 0, "roughnessFactor": 0.6}}],
    "buffers": [{"byteLength": len(buf), "uri": "bumpy.bin"}],
    "bufferViews": [
        {"buffer": 0, "byteOffset": 0, "byteLength": len(pb)},
        {"buffer": 0, "byteOffset": len(pb), "byteLength": len(nb)},
        {"buffer": 0, "byteOffset": len(pb) + len(nb), "byteLength": len(ib)},
    ],
    "accessors": [
        {"bufferView": 0, "componentType": 5126, "count": len(pos), "type": "VEC3", "min": lo, "max": hi},
        {"bufferView": 1, "componentType": 5126, "count": len(nrm), "type": "VEC3"},
        {"bufferView": 2, "componentType": 5125, "count": len(idx), "type": "SCALAR"},
    ],
}
path = sys.argv[1]
open(path[: -len("bumpy.gltf")] + "bumpy.bin", "wb").write(buf)
json.dump(gltf, open(path, "w"))
EOF
fi

SCENES=(cornell)
HELMET=/work/shared/assets/DamagedHelmet/DamagedHelmet.gltf
[ -f "$HELMET" ] && SCENES+=("$HELMET")
SCENES+=("$BUMPY")
ORDERS=(morton median sah median-sah)

LOG=$OUT/runs.log
: >"$LOG"
echo "| round | scene | order | triangles | order time (ms) | path tracer Mrays/s | bare Mrays/s | path / bare |"
echo "|---|---|---|---|---|---|---|---|"
for round in $(seq 1 "$ROUNDS"); do
    for scene in "${SCENES[@]}"; do
        # Rotate the orders' start each round, so none is always first.
        for k in "${!ORDERS[@]}"; do
            order=${ORDERS[$(((k + round - 1) % ${#ORDERS[@]}))]}
            text=$("$VKRT" bench "$scene" --raw-rays --backend "$BACKEND" --width "$SIZE" \
                --height "$SIZE" --spp "$SPP" --triangle-order "$order" 2>&1) || {
                echo "$text" >&2
                exit 1
            }
            printf '### round %s %s %s\n%s\n' "$round" "$scene" "$order" "$text" >>"$LOG"
            tri=$(sed -n 's/^triangle order: [a-z-]* over \([0-9]*\) triangles, computed in \([0-9.]*\) ms.*/\1 \2/p' <<<"$text")
            # The traversal ceiling's row: | scene | backend | size | path | bare | ratio | ...
            row=$(awk -F'|' '/traversal ceiling/ {c = 1; next} c && $3 ~ /'"$BACKEND"'/ {print $5, $6, $7; exit}' <<<"$text")
            read -r ntri ms <<<"$tri"
            read -r path bare ratio <<<"$row"
            echo "| $round | $(basename "$scene") | $order | $ntri | $ms | $path | $bare | $ratio |"
        done
    done
done
echo
echo "(full bench output: $LOG)"
[ -n "${NO_TIMING:-}" ] && exit 0
echo
cargo test --release --lib triangle_order::tests::print_order_times_at_1m -- --ignored --nocapture 2>&1 \
    | grep '^triangle order'
