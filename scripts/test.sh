#!/usr/bin/env bash
# The whole suite, as README's test command and .ci/run run it: every workspace test (CPU and
# lavapipe), then the build without Open Image Denoise (the `denoise` feature off: --denoise must
# exit 2). Run scripts/setup.sh first on a fresh machine.
#
# CI=true or VKRT_REQUIRE_GPU=1 makes it strict: every GPU test must run, with the validation layer
# (tests/support/strict.rs decides). This script sets VKRT_VALIDATION=1 so the `vkrt` binaries the
# tests start validate too. Extra arguments go to both cargo test runs (e.g. `-- --nocapture`).
#
# It ends with the ten slowest test binaries and one total line, summed from cargo's own
# "test result" lines.
set -euo pipefail
cd "$(dirname "$0")/.."
export VKRT_VALIDATION=1

log=$(mktemp "${TMPDIR:-/tmp}/vkrt-test.XXXXXX")
trap 'rm -f "$log"' EXIT
status=0
run() {
  # tee keeps cargo's output live; the log feeds the summary.
  "$@" 2>&1 | tee -a "$log" || status=$?
}
start=$(date +%s)
run cargo test --workspace --no-fail-fast "$@"
run cargo test --no-default-features --no-fail-fast --test denoise "$@"
end=$(date +%s)

echo
echo "slowest test binaries (seconds):"
awk '
  /^ *Running / { name = $2 }
  /^ *Doc-tests / { name = "doc-tests " $2 }
  /^test result:/ { for (i = 1; i <= NF; i++) if ($i == "in") { t = $(i + 1); sub(/s$/, "", t); printf "%8.1f  %s\n", t, name } }
' "$log" | sort -rn | head -10
awk -v wall=$((end - start)) '
  /^test result:/ {
    for (i = 1; i <= NF; i++) {
      if ($(i + 1) ~ /^passed/) p += $i
      if ($(i + 1) ~ /^failed/) f += $i
      if ($(i + 1) ~ /^ignored/) g += $i
    }
  }
  END {
    printf "%d tests ignored (long runs, run by hand: see README); %d s of tests\n", g, wall
    printf "tests: %d passed, %d failed\n", p, f
  }
' "$log"
exit $status
