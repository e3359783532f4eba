#!/usr/bin/env bash
# Headless viewer frame times and host traffic, for each binary given, in one run:
#   scripts/viewer_bench.sh BIN... (default: target/debug/vkrt)
# Per binary and view: 1280x720, FRAMES frames (default 30), medians after the first 5 frames,
# as `vkrt view` logs them at the end of a run. Views: path-traced while it adds samples, path-
# traced once converged (target 1 spp: tonemap and present only), and AO with the full filter.
set -euo pipefail
FRAMES=${FRAMES:-30}
bins=("$@")
[ ${#bins[@]} -eq 0 ] && bins=(target/debug/vkrt)
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
printf '0 set pt.target_spp 100000\n' > "$dir/tracing.txt"
printf '0 set pt.target_spp 1\n' > "$dir/converged.txt"
printf '0 set ao.filter full\n' > "$dir/ao.txt"
printf '| binary | view | frame ms | render ms | present ms | host bytes read/frame | host bytes written/frame |\n'
printf '|---|---|---|---|---|---|---|\n'
for bin in "${bins[@]}"; do
  for case in tracing converged ao; do
    view=pt; [ "$case" = ao ] && view=ao
    log=$(RUST_LOG=info "$bin" view --headless --width 1280 --height 720 --frames "$FRAMES" --view "$view" \
      --script "$dir/$case.txt" 2>&1 >/dev/null | grep -E 'timing over|host traffic')
    t=$(echo "$log" | sed -n 's/.*frame \([0-9.]*\), render \([0-9.]*\), UI [0-9.]*, present \([0-9.]*\).*/\1 | \2 | \3/p')
    b=$(echo "$log" | sed -n 's/.*read \([0-9]*\), written \([0-9]*\).*/\1 | \2/p')
    printf '| %s | %s | %s | %s |\n' "$bin" "$case" "$t" "$b"
  done
done
