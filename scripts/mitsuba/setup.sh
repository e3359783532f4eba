#!/usr/bin/env bash
# The Mitsuba 3 comparison's Python environment (not needed by CI): a venv with pip mitsuba
# 3.9.1 (llvm_ad_rgb), numpy and OpenEXR, and Debian's libllvm19, which Dr.Jit loads.
set -euo pipefail
VENV=${1:-/tmp/mitsuba-venv}
if ! dpkg -s libllvm19 >/dev/null 2>&1; then
    apt-get install -y -q libllvm19
fi
python3 -m venv "$VENV"
"$VENV/bin/pip" install -q mitsuba==3.9.1 numpy OpenEXR
echo "ready: $VENV/bin/python scripts/mitsuba/compare.py --vkrt target/release/vkrt"
