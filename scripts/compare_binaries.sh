#!/usr/bin/env bash
# Render times of several vkrt binaries on one command line, alternating the binaries in rounds
# so that all see the same machine (timings here vary up to 2x between runs: only ratios within
# one run mean anything). Prints each round's times, then each binary's median.
#
#   scripts/compare_binaries.sh ROUNDS "RENDER ARGS" BIN...
#   scripts/compare_binaries.sh 3 "cornell --width 256 --height 256 --spp 64" old/vkrt target/release/vkrt
#
# The first round of a binary that has not run this scene yet includes its shader compile (Mesa
# caches it on disk), so give at least 2 rounds and read the later ones.
set -euo pipefail
rounds=$1
args=$2
shift 2
out=$(mktemp -d)
for r in $(seq "$rounds"); do
  for b in "$@"; do
    # shellcheck disable=SC2086
    t=$("$b" render $args -o "$out/x.png" 2>&1 | sed -n 's/.* spp in \([0-9.]*\) s.*/\1/p')
    echo "round $r: $b ${t:-failed} s"
    echo "$t" >>"$out/$(echo "$b" | tr '/' '_').times"
  done
done
for b in "$@"; do
  f="$out/$(echo "$b" | tr '/' '_').times"
  echo "median $b: $(sort -n "$f" | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}') s"
done
rm -rf "$out"
