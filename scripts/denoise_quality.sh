#!/usr/bin/env bash
# Open Image Denoise's two ways of using the AOVs (issue 30), scored against a high-spp vkrt
# reference: "before" gives the beauty filter the noisy albedo and normal as rendered (no
# cleanAux), "after" is `vkrt render --denoise` today (each AOV prefiltered by its own RT filter,
# then cleanAux). Prints | scene | spp | FLIP before | FLIP after | relMSE before | relMSE after |.
#
#   scripts/denoise_quality.sh [OUT_DIR]     (default target/denoise_quality)
#
# Environment: VKRT (default target/release/vkrt), SIZE (256), REF_SPP (spp of each of the
# reference's two halves, 512), SPPS ("4 16 64"), HELMET (DamagedHelmet.gltf's path).
# Renders are kept in OUT_DIR and reused when present (delete them after changing the renderer).
# Scoring is `denoise::with_oidn::denoise_quality_table` in tests/denoise.rs (ignored unless
# asked for), so before and after are computed by vkrt's own denoise module, and relMSE and FLIP
# by vkrt::compare::metrics (relMSE per pixel with the reference's own noise taken away; FLIP after
# tonemapping to sRGB, the reference's noise left in). About 16 minutes of rendering on 2 cores
# (lavapipe, shared with a build), plus the suite's build if it is not built.
set -euo pipefail
cd "$(dirname "$0")/.."
VKRT=${VKRT:-target/release/vkrt}
OUT=${1:-target/denoise_quality}
SIZE=${SIZE:-256}
REF_SPP=${REF_SPP:-512}
SPPS=${SPPS:-4 16 64}
HELMET=${HELMET:-/work/shared/assets/DamagedHelmet/DamagedHelmet.gltf}
mkdir -p "$OUT"
[ -x "$VKRT" ] || cargo build --release --bin vkrt

render() { # NAME SCENE ARGS...
  local out="$OUT/$1.exr" scene=$2
  shift 2
  if [ ! -s "$out" ]; then
    echo "rendering $out" >&2
    "$VKRT" render "$scene" --width "$SIZE" --height "$SIZE" "$@" -o "$out" >/dev/null
  fi
}

for name in cornell helmet; do
  src=cornell
  [ "$name" = helmet ] && src=$HELMET
  set -- "$name" "$src"
  # The reference: two halves with the independent sampler and seeds of their own, so none of
  # its random numbers are the noisy renders'.
  render "$1_ref_a" "$2" --sampler independent --seed 101 --spp "$REF_SPP"
  render "$1_ref_b" "$2" --sampler independent --seed 202 --spp "$REF_SPP"
  for spp in $SPPS; do
    render "$1_$spp" "$2" --seed 7 --spp "$spp" --denoise --aov albedo,normal
  done
done

VKRT_DENOISE_QUALITY="$OUT" VKRT_DENOISE_QUALITY_SCENES="cornell helmet" \
  VKRT_DENOISE_QUALITY_SPPS="$SPPS" \
  cargo test --test suite -- --ignored --exact --nocapture \
  denoise::with_oidn::denoise_quality_table 2>&1 | grep -E '^\|'
