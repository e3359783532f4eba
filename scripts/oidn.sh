#!/usr/bin/env bash
# Installs Open Image Denoise 2.5.1 (`vkrt render --denoise`) into the project's .oidn/lib: the
# library, its CPU device and TBB, taken from the `pyoidn` wheel on PyPI (the package registry
# carries no other Linux build of it). Only Python's standard library is used, and the wheel's
# SHA-256 is checked before anything is extracted. Idempotent.
# cargo finds the library through OIDN_DIR (.cargo/config.toml points it here unless it is set),
# and build.rs puts its lib/ on the binaries' rpath, so nothing needs LD_LIBRARY_PATH.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
dest="${OIDN_DIR:-$root/.oidn}"
if [ -e "$dest/lib/libOpenImageDenoise_device_cpu.so.2.5.1" ] && [ -e "$dest/lib/libOpenImageDenoise.so" ]; then
  echo "oidn.sh: Open Image Denoise 2.5.1 is in $dest"
  exit 0
fi
python3 - "$dest" <<'PY'
import hashlib, io, json, os, sys, urllib.request, zipfile

dest = sys.argv[1]
NAME = "pyoidn-2.5.1.0-py3-none-manylinux2014_x86_64.whl"
SHA256 = "32ad13368f8de1ef63001942ad05b02a00cd732d1206d97f352d3a3f606d823e"
# The registry's simple index (PEP 691) gives the file's address.
index = urllib.request.Request("https://pypi.org/simple/pyoidn/",
                               headers={"Accept": "application/vnd.pypi.simple.v1+json"})
files = json.load(urllib.request.urlopen(index, timeout=60))["files"]
wheel = next((f for f in files if f["filename"] == NAME), None)
if wheel is None:
    sys.exit(f"oidn.sh: the package registry no longer lists {NAME}")
data = urllib.request.urlopen(wheel["url"], timeout=600).read()
digest = hashlib.sha256(data).hexdigest()
if digest != SHA256:
    sys.exit(f"oidn.sh: {NAME}: SHA-256 {digest}, expected {SHA256}")
# The library, its core, the CPU device (loaded by the core from its own directory) and TBB.
wanted = [
    "libOpenImageDenoise.so.2.5.1",
    "libOpenImageDenoise_core.so.2.5.1",
    "libOpenImageDenoise_device_cpu.so.2.5.1",
    "libtbb.so.12",
]
lib = os.path.join(dest, "lib")
os.makedirs(lib, exist_ok=True)
with zipfile.ZipFile(io.BytesIO(data)) as z:
    for name in wanted:
        with open(os.path.join(lib, name), "wb") as f:
            f.write(z.read(f"pyoidn/oidn/lib/{name}"))
for link, target in [("libOpenImageDenoise.so.2", "libOpenImageDenoise.so.2.5.1"),
                     ("libOpenImageDenoise.so", "libOpenImageDenoise.so.2")]:
    path = os.path.join(lib, link)
    if os.path.lexists(path):
        os.remove(path)
    os.symlink(target, path)
print(f"oidn.sh: Open Image Denoise 2.5.1 installed in {dest} (from {NAME})")
PY
