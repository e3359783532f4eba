#!/usr/bin/env bash
# What each binary copies to the host, in one run, binaries alternating:
#   scripts/host_traffic.sh BIN...            (default: target/release/vkrt)
# Per binary: `vkrt render cornell` at SIZE x SIZE (default 1024) and SPP samples (default 64):
# wall time, submissions and the summary's host bytes per submission; then the viewer's
# steady-state host traffic per frame (scripts/viewer_bench.sh, FRAMES frames, default 12).
# ROUNDS (default 1) repeats the render loop.
set -uo pipefail
SIZE=${SIZE:-1024}
SPP=${SPP:-64}
ROUNDS=${ROUNDS:-1}
bins=("$@")
[ ${#bins[@]} -eq 0 ] && bins=(target/release/vkrt)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
printf '| round | binary | wall s | submissions | host bytes/submission |\n|---|---|---|---|---|\n'
for r in $(seq 1 "$ROUNDS"); do
  for i in "${!bins[@]}"; do
    bin=${bins[$i]}
    start=$(date +%s.%N)
    log=$("$bin" render cornell --width "$SIZE" --height "$SIZE" --spp "$SPP" -o "$out/$i.png" 2>&1)
    end=$(date +%s.%N)
    line=$(echo "$log" | grep -E 'submissions, ')
    subs=$(echo "$line" | sed -n 's/.*vkrt: \([0-9]*\) submissions.*/\1/p')
    bytes=$(echo "$line" | sed -n 's/.*submissions, \([0-9.]*\) bytes.*/\1/p')
    printf '| %s | %s | %.1f | %s | %s |\n' "$r" "$bin" "$(echo "$end - $start" | bc)" "$subs" "$bytes"
  done
done
for i in "${!bins[@]}"; do
  [ "$i" -gt 0 ] && { cmp -s "$out/0.png" "$out/$i.png" && echo "PNG of ${bins[$i]}: identical to ${bins[0]}'s" || echo "PNG of ${bins[$i]}: differs from ${bins[0]}'s"; }
done
FRAMES=${FRAMES:-12} bash "$(dirname "$0")/viewer_bench.sh" "${bins[@]}"
