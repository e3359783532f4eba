#!/usr/bin/env bash
# Installs every system package vkrt needs on a fresh Debian 12 machine. Idempotent; run as root.
# Lavapipe with ray tracing needs Mesa >= 24.1, which only bookworm-backports carries.
set -euo pipefail

if [ "$(id -u)" -ne 0 ]; then
  echo "setup.sh: must run as root (it installs Debian packages)" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive

# Reuse the mirror the system already uses, so the backports suite comes from the same place.
mirror=""
for f in /etc/apt/sources.list.d/debian.sources /etc/apt/sources.list.d/*.sources; do
  [ -f "$f" ] || continue
  mirror=$(awk '/^URIs:/{u=$2} /^Suites:/ && / bookworm( |$)|^Suites: bookworm$/{print u; exit}' "$f")
  [ -n "$mirror" ] && break
done
if [ -z "$mirror" ] && [ -f /etc/apt/sources.list ]; then
  mirror=$(awk '$1=="deb" && $3=="bookworm"{print $2; exit}' /etc/apt/sources.list)
fi
mirror=${mirror:-http://deb.debian.org/debian}

backports=/etc/apt/sources.list.d/vkrt-bookworm-backports.sources
if ! grep -rqs "bookworm-backports" /etc/apt/sources.list /etc/apt/sources.list.d/; then
  cat >"$backports" <<SRC
Types: deb
URIs: $mirror
Suites: bookworm-backports
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
SRC
fi

# The viewer: winit loads the X11 libraries at run time; its tests run it under Xvfb, drive it with
# xdotool, check the server answers with xdpyinfo (x11-utils) and take screenshots with
# ImageMagick's import. graphviz: tests/graph_dot.rs renders the plan's DOT with `dot`, and in CI
# (VKRT_REQUIRE_GPU=1 or CI=true) a missing tool fails those tests rather than skipping them.
pkgs="ca-certificates libvulkan-dev libshaderc-dev glslang-dev glslang-tools spirv-tools vulkan-validationlayers vulkan-tools pkg-config build-essential"
pkgs="$pkgs libx11-6 libx11-xcb1 libxcursor1 libxrandr2 libxi6 libxkbcommon-x11-0 xvfb xdotool x11-utils imagemagick"
pkgs="$pkgs graphviz"
# OpenImageIO's oiiotool: tests/aov_exr.rs reads the AOV layers back with it, an EXR reader
# independent of the exr crate that writes them (and, like `dot`, required in CI).
pkgs="$pkgs openimageio-tools"
pkgs="$pkgs slurmctld slurmd slurm-client munge" # tests/slurm_cluster.rs: a one-node Slurm cluster (scripts/slurm/local-cluster.sh), required in CI
# python3: scripts/oidn.sh unpacks and checks the Open Image Denoise wheel with it. procps (kill,
# ps, pgrep): minimal images lack it, and finding a hung test's processes needs it.
pkgs="$pkgs python3 procps"

installed() {
  [ "$(dpkg-query -W -f='${Status}' "$1" 2>/dev/null)" = "install ok installed" ]
}
missing=""
for p in $pkgs; do
  installed "$p" || missing="$missing $p"
done
mesa=$(dpkg-query -W -f='${Version}' mesa-vulkan-drivers 2>/dev/null || true)
if [ -n "$missing" ] || ! installed mesa-vulkan-drivers || ! dpkg --compare-versions "${mesa:-0}" ge 24.1; then
  apt-get update -q
  apt-get install -y -q --no-install-recommends $pkgs
  apt-get install -y -q --no-install-recommends -t bookworm-backports mesa-vulkan-drivers
fi

mesa=$(dpkg-query -W -f='${Version}' mesa-vulkan-drivers)
if ! dpkg --compare-versions "$mesa" ge 24.1; then
  echo "setup.sh: mesa-vulkan-drivers $mesa is older than 24.1; lavapipe lacks ray tracing" >&2
  exit 1
fi

if ! command -v cargo >/dev/null 2>&1; then
  echo "setup.sh: cargo not found; install a Rust toolchain (1.95+) first" >&2
  exit 1
fi
bash "$(dirname "$0")/oidn.sh"
echo "setup.sh: system packages ready (mesa-vulkan-drivers $mesa), Open Image Denoise in .oidn"
