#!/usr/bin/env bash
# The GPU check (issue 30, item 8): vkrt's speed and correctness on a lent machine with one NVIDIA
# H100 or H200, no network and no display, in one short call. Two halves:
#
#   scripts/gpu-check.sh prepare   HERE: packs what must travel into .gpu-check/ (ignored through
#                                  .git/info/exclude): the release binary (stripped, xz), Open Image
#                                  Denoise's libraries (xz), DamagedHelmet, and the Vulkan loader's
#                                  .deb files; checks what travels fits the device tool's 64 MiB; and
#                                  prints the exact `run` call to make.
#   scripts/gpu-check.sh run       ON THE GPU MACHINE: unpacks the loader and the bundle, then prints
#                                  one markdown table: vkrt info, the furnace and backends-agree checks,
#                                  vkrt render on each backend (time, Mrays/s), vkrt bench --raw-rays,
#                                  the headless viewer for 200 frames, adaptive against uniform sampling.
#                                  With OUT set, the table and the full log are also written there
#                                  (gpu-check.md, gpu-check.log).
#   scripts/gpu-check.sh run --local   (or GPU_CHECK_LOCAL=1) the same here, on lavapipe, at tiny sizes,
#                                  without the loader's .deb files: the whole script end to end in a
#                                  few minutes.
#
# Every step has its own timeout and the run a total budget (GPU_CHECK_BUDGET seconds, 300 by
# default, so that it fits 8 minutes with the machine's start and the transfers); a step that fails
# or times out puts its error in the table and the run goes on; steps past the budget are listed as
# skipped. The table's EXR statistics come from scripts/gpu-check/exrstat.py (standard library only).
# Adaptive rows need `vkrt render --noise-threshold`; a binary without it gets "n/a" there.
# prepare snapshots target/release/vkrt: rerun it after every rebuild that should be measured.
# Knobs: GPU_CHECK_VKRT (a binary to run instead of the bundle's), GPU_CHECK_FRAMES (viewer
# frames), GPU_CHECK_NOISE_THRESHOLD (0.01, Cycles' default), GPU_CHECK_ASSETS (where
# DamagedHelmet/ is, for prepare).
set -uo pipefail

root="$(cd "$(dirname "$0")/.." && pwd)"
pack="$root/.gpu-check"
exrstat="$root/scripts/gpu-check/exrstat.py"

usage() {
  sed -n '2,/^set -uo/p' "$0" | sed '$d; s/^# \{0,1\}//'
  exit 2
}

# ---------------------------------------------------------------------------------------------
# prepare (here)
# ---------------------------------------------------------------------------------------------

# The folder of DamagedHelmet: GPU_CHECK_ASSETS, or the shared assets beside the checkout.
find_helmet() {
  local d
  for d in "${GPU_CHECK_ASSETS:-}" "$root/../shared/assets" /work/shared/assets "$root/shared/assets"; do
    [ -n "$d" ] && [ -f "$d/DamagedHelmet/DamagedHelmet.glb" ] && { echo "$d/DamagedHelmet/DamagedHelmet.glb"; return 0; }
  done
  return 1
}

prepare() {
  set -e
  cd "$root"
  local bin=target/release/vkrt
  if [ ! -x "$bin" ]; then
    echo "gpu-check: $bin is missing: cargo build --release --bin vkrt"
    cargo build --release --bin vkrt
  fi
  # A binary older than the sources would measure something else than the tree.
  local newer
  newer=$(find src shaders_glsl build.rs Cargo.toml Cargo.lock -newer "$bin" -type f 2>/dev/null | head -3 | tr '\n' ' ')
  if [ -n "$newer" ]; then
    echo "gpu-check: WARNING: sources newer than $bin (${newer}...): rebuild with cargo build --release --bin vkrt first if those changes should be measured"
  fi

  local exclude
  exclude="$(git rev-parse --git-path info/exclude)"
  mkdir -p "$(dirname "$exclude")"
  grep -qxF '/.gpu-check/' "$exclude" 2>/dev/null || echo '/.gpu-check/' >>"$exclude"
  mkdir -p "$pack"

  local stage
  stage=$(mktemp -d)
  trap 'rm -rf "$stage"' RETURN

  # The binary, stripped (19 MB -> 16 MB, 4.6 MB in xz).
  echo "gpu-check: packing $bin"
  cp "$bin" "$stage/vkrt"
  strip "$stage/vkrt" 2>/dev/null || true
  xz -6 -T2 -c "$stage/vkrt" >"$pack/vkrt.xz.tmp"
  mv "$pack/vkrt.xz.tmp" "$pack/vkrt.xz"

  # Open Image Denoise: the binary needs libOpenImageDenoise.so.2 (and through it the core and
  # TBB) to start at all; the CPU device is loaded for --denoise. 56 MB, 47 MB in xz: packed once,
  # again only when the libraries change.
  local oidn="$root/.oidn/lib" libs=(libOpenImageDenoise.so.2.5.1 libOpenImageDenoise_core.so.2.5.1 libOpenImageDenoise_device_cpu.so.2.5.1 libtbb.so.12)
  local l stamp=""
  for l in "${libs[@]}"; do
    [ -f "$oidn/$l" ] || { echo "gpu-check: $oidn/$l is missing: run scripts/oidn.sh"; exit 1; }
    stamp+="$l $(stat -c %s-%Y "$oidn/$l") "
  done
  if [ ! -f "$pack/oidn.tar.xz" ] || [ "$(cat "$pack/oidn.stamp" 2>/dev/null)" != "$stamp" ]; then
    echo "gpu-check: packing Open Image Denoise (about a minute, once)"
    mkdir -p "$stage/lib"
    for l in "${libs[@]}"; do cp "$oidn/$l" "$stage/lib/"; done
    ln -s libOpenImageDenoise.so.2.5.1 "$stage/lib/libOpenImageDenoise.so.2"
    tar -C "$stage" -cf - lib | xz -9 -T2 >"$pack/oidn.tar.xz.tmp"
    mv "$pack/oidn.tar.xz.tmp" "$pack/oidn.tar.xz"
    echo "$stamp" >"$pack/oidn.stamp"
  fi

  # Scenes: Beacon is tracked (tests/data/models/Beacon travels with the tree); DamagedHelmet is
  # in the shared assets beside the checkout, which do not travel.
  local helmet
  if helmet=$(find_helmet); then
    mkdir -p "$pack/scenes"
    cp "$helmet" "$pack/scenes/DamagedHelmet.glb"
  else
    echo "gpu-check: DamagedHelmet not found (GPU_CHECK_ASSETS, ../shared/assets): the run uses Beacon instead"
    rm -f "$pack/scenes/DamagedHelmet.glb"
  fi

  # The Vulkan loader (and glvnd, which NVIDIA's ICD library needs), as the device README says.
  mkdir -p "$pack/gl"
  if ! ls "$pack"/gl/libvulkan1_*.deb >/dev/null 2>&1; then
    if ls "$root"/.gl/libvulkan1_*.deb >/dev/null 2>&1; then
      cp "$root"/.gl/*.deb "$pack/gl/"
    else
      echo "gpu-check: downloading the loader's .deb files (apt-get download, amd64)"
      mkdir -p /tmp/amd64/partial
      local o=(-oAPT::Architecture=amd64 -oAPT::Architectures=amd64 -oDir::State::Lists=/tmp/amd64)
      apt-get "${o[@]}" -q update >/dev/null
      (cd "$pack/gl" && apt-get "${o[@]}" -q download libvulkan1 libegl1 libglvnd0 libopengl0 libgl1 libglx0 libgles2)
    fi
  fi

  git rev-parse HEAD >"$pack/commit"
  sha256sum "$bin" | cut -d' ' -f1 >"$pack/vkrt.sha256"
  date -u +%FT%TZ >"$pack/prepared"

  # What travels: tracked and untracked-not-ignored files, plus what is carried.
  local tree carried total limit=$((64 * 1024 * 1024))
  tree=$(git ls-files -z -co --exclude-standard | xargs -0 stat -c %s 2>/dev/null | awk '{s+=$1} END {print s+0}')
  carried=$(du -sb "$pack" | cut -f1)
  total=$((tree + carried))
  awk -v t="$total" -v a="$tree" -v c="$carried" 'BEGIN {
    printf "gpu-check: travels %.1f MiB (tree %.1f MiB, .gpu-check %.1f MiB) of 64 MiB\n", t / 1048576, a / 1048576, c / 1048576 }'
  if [ "$total" -gt "$limit" ]; then
    echo "gpu-check: too large for the device tool: remove untracked files, or drop $pack/scenes (Beacon is used then)"
    exit 1
  fi
  cat <<EOF

gpu-check: ready. Make this call (device tool \`run\`; no kind, so an H100 or an H200):
  command:   bash scripts/gpu-check.sh run
  carry:     [".gpu-check"]
  timeout_s: 480
The table is printed at the end of the output and written to \$OUT/gpu-check.md with the full log in
\$OUT/gpu-check.log. Leave a minute: the run itself is bounded by GPU_CHECK_BUDGET (300 s).
EOF
}

# ---------------------------------------------------------------------------------------------
# run (on the GPU machine, or --local here)
# ---------------------------------------------------------------------------------------------

T0=$SECONDS
TABLE=""
LOG=""
WORK=""

# calc EXPR [FORMAT]: arithmetic on decimals without bc (not on every image): awk, "?" if it fails.
calc() { awk "BEGIN { x = $1; printf \"${2:-%.1f}\", x }" 2>/dev/null || printf '?'; }

log() { printf '%s\n' "$*" | tee -a "$LOG" >&2; }

# One line of the table; '|' in cells would break it.
row() {
  local a="${1//|//}" b="${2//|//}" c="${3//|//}"
  TABLE+="| $a | $b | $c |"$'\n'
}

# What a failed step said: its first line naming an error, or its last line.
error_of() {
  local f=$1 line
  line=$(grep -i -m1 -E 'error|panic|fail|unsupported|not supported' "$f" || true)
  [ -n "$line" ] || line=$(grep -v '^\s*$' "$f" | tail -1)
  printf '%s' "${line:0:240}"
}

# step NAME TIMEOUT CMD...: runs CMD with the step's timeout (capped by what is left of the
# budget), its output in $STEP_OUT, logged; sets STEP_RC and STEP_S. Returns 0 if it ran and
# succeeded. A step past the budget is not run (STEP_RC=125).
STEP_OUT=""
STEP_RC=0
STEP_S=0
step() {
  local name=$1 limit=$2
  shift 2
  local left=$((BUDGET - (SECONDS - T0)))
  STEP_OUT="$WORK/step.$((++NSTEP)).txt"
  : >"$STEP_OUT"
  if [ "$left" -lt 5 ]; then
    STEP_RC=125 STEP_S=0
    log "== $name: skipped, the budget of ${BUDGET}s is spent"
    return 1
  fi
  [ "$limit" -gt "$left" ] && limit=$left
  log "== $name (timeout ${limit}s): $*"
  local t=$EPOCHREALTIME
  timeout -k 5 "$limit" "$@" >"$STEP_OUT" 2>&1
  STEP_RC=$?
  STEP_S=$(calc "$EPOCHREALTIME - $t")
  cat "$STEP_OUT" >>"$LOG"
  log "== $name: rc $STEP_RC in ${STEP_S}s"
  return "$STEP_RC"
}

# The cell of a step that did not succeed.
failed() {
  case $STEP_RC in
    125) printf 'skipped (time budget %ss spent)' "$BUDGET" ;;
    124 | 137) printf 'TIMEOUT after %ss; last output: %s' "$STEP_S" "$(error_of "$STEP_OUT")" ;;
    *) printf 'FAILED (rc %s): %s' "$STEP_RC" "$(error_of "$STEP_OUT")" ;;
  esac
}

# `vkrt render`'s summary line: "NAME WxH N spp in S s: X Msamples/s, Y Mrays/s".
render_summary() {
  sed -n 's/^vkrt: .* \([0-9]*\) spp in \([0-9.]*\) s: \([0-9.]*\) Msamples\/s, \([0-9.]*\) Mrays\/s.*/\1 spp in \2 s, \4 Mrays\/s/p' "$1" | tail -1
}
render_secs() { sed -n 's/^vkrt: .* spp in \([0-9.]*\) s: .*/\1/p' "$1" | tail -1; }
first_frame() { sed -n 's/.*first frame \([0-9.]*\) s.*/\1/p' "$1" | tail -1; }

run_check() {
  local local_mode=$1
  BUDGET=${GPU_CHECK_BUDGET:-300}
  NSTEP=0
  WORK=$(mktemp -d /tmp/vkrt-gpu-check.XXXXXX)
  local outdir=${OUT:-$WORK}
  mkdir -p "$outdir"
  LOG="$outdir/gpu-check.log"
  : >"$LOG"
  cd "$root" || exit 1

  # Sizes: the GPU's, or tiny ones for lavapipe.
  local W H SPP TL BW BSPP VW VH VF AW ASPP AREF ATL AMIN ATH FW FSPP
  if [ "$local_mode" = 1 ]; then
    W=64 H=64 SPP=8 TL=30 BW=32 BSPP=4 VW=160 VH=90 VF=${GPU_CHECK_FRAMES:-20}
    AW=32 ASPP=64 AREF=1024 ATL=30 AMIN=8 FW=16 FSPP=32
  else
    W=1024 H=1024 SPP=256 TL=25 BW=1024 BSPP=64 VW=1280 VH=720 VF=${GPU_CHECK_FRAMES:-200}
    AW=256 ASPP=1024 AREF=16384 ATL=40 AMIN=32 FW=256 FSPP=256
  fi
  ATH=${GPU_CHECK_NOISE_THRESHOLD:-0.01}

  log "gpu-check: $(date -u +%FT%TZ), $(uname -n), local=$local_mode, budget ${BUDGET}s, log $LOG"
  [ -f "$pack/commit" ] && log "gpu-check: bundle of commit $(cat "$pack/commit"), prepared $(cat "$pack/prepared" 2>/dev/null)"

  # The loader: the GPU machine has no libvulkan.
  if [ "$local_mode" != 1 ]; then
    if ls "$pack"/gl/*.deb >/dev/null 2>&1; then
      local f
      for f in "$pack"/gl/*.deb; do dpkg -x "$f" / >>"$LOG" 2>&1 || log "gpu-check: dpkg -x $f failed"; done
      ldconfig >>"$LOG" 2>&1
    else
      log "gpu-check: no loader .deb files in $pack/gl (run prepare here)"
    fi
    [[ $(ldconfig -p 2>/dev/null) == *libvulkan.so.1* ]] || log "gpu-check: WARNING: no libvulkan after unpacking"
    command -v nvidia-smi >/dev/null && nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader >>"$LOG" 2>&1
  fi

  # The binary: from the bundle (what travelled), else (here) target/release/vkrt.
  local V
  if [ -n "${GPU_CHECK_VKRT:-}" ]; then
    V=$GPU_CHECK_VKRT
  elif [ -f "$pack/vkrt.xz" ] && [ -f "$pack/oidn.tar.xz" ]; then
    local b="$WORK/bundle"
    mkdir -p "$b"
    if command -v xz >/dev/null; then
      xz -dc "$pack/vkrt.xz" >"$b/vkrt" && tar -C "$b" -xJf "$pack/oidn.tar.xz"
    else
      python3 -c 'import lzma, sys, tarfile, shutil
shutil.copyfileobj(lzma.open(sys.argv[1]), open(sys.argv[3] + "/vkrt", "wb"))
tarfile.open(sys.argv[2]).extractall(sys.argv[3])' "$pack/vkrt.xz" "$pack/oidn.tar.xz" "$b"
    fi
    chmod +x "$b/vkrt"
    export LD_LIBRARY_PATH="$b/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
    V="$b/vkrt"
  elif [ "$local_mode" = 1 ] && [ -x "$root/target/release/vkrt" ]; then
    V="$root/target/release/vkrt"
  else
    echo "gpu-check: no bundle in $pack (run scripts/gpu-check.sh prepare first)" | tee -a "$LOG"
    exit 1
  fi
  log "gpu-check: unpacked in $((SECONDS - T0))s; binary $V"

  # Scenes.
  local helmet=""
  if [ -f "$pack/scenes/DamagedHelmet.glb" ]; then
    helmet="$pack/scenes/DamagedHelmet.glb"
  elif [ "$local_mode" = 1 ] && helmet=$(find_helmet); then
    :
  else
    helmet="$root/tests/data/models/Beacon/Beacon.gltf"
  fi
  local hname
  hname=$(basename "$helmet" | sed 's/\.[a-z]*$//')

  TABLE="| check | result | s |"$'\n'"|---|---|---|"$'\n'

  # --- vkrt info; a missing driver gets NVIDIA's ICD named, as the device README says.
  local has_query=0 has_pipe=0
  step "info" 30 "$V" info
  if [ "$local_mode" != 1 ] && ! grep -q 'ray-tracing pipeline: yes' "$STEP_OUT" \
    && [ -f /usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json ]; then
    export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
    export __EGL_VENDOR_LIBRARY_FILENAMES=/usr/local/nvidia/share/glvnd/egl_vendor.d/10_nvidia.json
    log "gpu-check: no ray-tracing device found: VK_DRIVER_FILES=$VK_DRIVER_FILES"
    step "info (NVIDIA ICD named)" 30 "$V" info
  fi
  if [ "$STEP_RC" = 0 ]; then
    grep -q 'ray query: yes' "$STEP_OUT" && has_query=1
    grep -q 'ray-tracing pipeline: yes' "$STEP_OUT" && has_pipe=1
    local dev drv
    dev=$(sed -n 's/^\[0\] //p' "$STEP_OUT" | head -1)
    drv=$(sed -n 's/^ *driver: //p' "$STEP_OUT" | head -1)
    row "vkrt info" "$dev; $drv; ray query: $([ $has_query = 1 ] && echo yes || echo no), pipeline: $([ $has_pipe = 1 ] && echo yes || echo no); $(grep -c '^\[' "$STEP_OUT") device(s)" "$STEP_S"
  else
    row "vkrt info" "$(failed)" "$STEP_S"
  fi
  local backends=()
  [ $has_query = 1 ] && backends+=(query)
  [ $has_pipe = 1 ] && backends+=(pipeline)
  local bk
  unsupported() { row "$1" "$2: unsupported on this device (vkrt info)" "-"; }

  # --- the furnace: inside the built-in sphere (emission 1, albedo 0.5) every pixel converges
  # to 1 (1 - 0.5^(d+1)) / (1 - 0.5) at max depth d (tests/light_transport.rs).
  local want
  want=$(python3 -c 'print(repr((1 - 0.5 ** 33) / 0.5))')
  for bk in query pipeline; do
    if [[ " ${backends[*]} " != *" $bk "* ]]; then unsupported "furnace ($bk)" "$bk"; continue; fi
    if step "furnace $bk" 60 "$V" render furnace --backend "$bk" --width $FW --height $FW --spp $FSPP \
      --max-depth 32 --seed 1 --sampler independent -o "$WORK/furnace-$bk.exr" \
      && python3 "$exrstat" furnace "$WORK/furnace-$bk.exr" "$want" >>"$STEP_OUT" 2>&1; then
      row "furnace ($bk), ${FW}x$FW $FSPP spp, depth 32" "$(tail -1 "$STEP_OUT")" "$STEP_S"
    else
      [ "$STEP_RC" = 0 ] && STEP_RC=1
      row "furnace ($bk)" "$(failed)" "$STEP_S"
    fi
  done

  # --- the backends agree: the same seed gives the same image (tests/backends.rs), and images of
  # independent seeds have the same mean (difference within 4.5 standard errors).
  if [ ${#backends[@]} -lt 2 ]; then
    row "backends agree" "n/a: one backend here (${backends[*]:-none})" "-"
  else
    local ok=1 s=0 res=""
    for bk in query pipeline; do
      step "cornell $bk seed 1" 60 "$V" render --backend $bk --width $AW --height $AW --spp 16 --seed 1 -o "$WORK/agree-$bk-1.exr" || ok=0
      s=$(calc "$s + $STEP_S")
    done
    step "cornell pipeline seed 2" 60 "$V" render --backend pipeline --width $AW --height $AW --spp 16 --seed 2 -o "$WORK/agree-pipeline-2.exr" || ok=0
    s=$(calc "$s + $STEP_S")
    if [ $ok = 1 ]; then
      res="same seed: $(python3 "$exrstat" same "$WORK/agree-query-1.exr" "$WORK/agree-pipeline-1.exr" 2>&1 | tail -1)"
      res+="; seeds 1 (query) and 2 (pipeline): $(python3 "$exrstat" agree "$WORK/agree-query-1.exr" "$WORK/agree-pipeline-2.exr" 2>&1 | tail -1)"
      log "backends agree: $res"
      row "backends agree, cornell ${AW}x$AW 16 spp" "$res" "$s"
    else
      row "backends agree" "$(failed)" "$s"
    fi
  fi

  # --- vkrt render on each backend: time and Mrays/s (--time-limit bounds a slow one).
  local scene label
  for scene in cornell "$helmet"; do
    label=$([ "$scene" = cornell ] && echo cornell || echo "$hname")
    for bk in query pipeline; do
      if [[ " ${backends[*]} " != *" $bk "* ]]; then unsupported "render $label ($bk)" "$bk"; continue; fi
      if step "render $label $bk" $((TL + 30)) "$V" render "$scene" --backend $bk --width $W --height $H --spp $SPP \
        --time-limit $TL -o "$WORK/render-$label-$bk.exr"; then
        row "render $label ($bk), ${W}x$H" "$(render_summary "$STEP_OUT") (first frame $(first_frame "$STEP_OUT") s)" "$STEP_S"
      else
        row "render $label ($bk)" "$(failed)" "$STEP_S"
      fi
    done
  done

  # --- vkrt bench --raw-rays: the path tracer's ray rate and the bare traversal ceiling.
  for scene in cornell "$helmet"; do
    label=$([ "$scene" = cornell ] && echo cornell || echo "$hname")
    if step "bench --raw-rays $label" 120 "$V" bench "$scene" --width $BW --height $BW --spp $BSPP --raw-rays; then
      # The ceiling table's rows: | scene | backend | size | path Mrays/s | bare Mrays/s | path / bare | ...
      local cells
      cells=$(awk -F'|' '/^traversal ceiling/ {t=1} t && NF > 8 && $3 !~ /backend|---/ {
        gsub(/^ +| +$/, "", $3); gsub(/ /, "", $5); gsub(/ /, "", $6); gsub(/ /, "", $7)
        printf "%s%s: path %s, bare %s Mrays/s, ratio %s", sep, $3, $5, $6, $7; sep="; " }' "$STEP_OUT")
      [ -n "$cells" ] || cells="no ceiling table: $(error_of "$STEP_OUT")"
      row "bench --raw-rays $label ${BW}x$BW $BSPP spp" "$cells" "$STEP_S"
    else
      row "bench --raw-rays $label" "$(failed)" "$STEP_S"
    fi
  done

  # --- the viewer, headless, VF frames (scripts/viewer_bench.sh's views): the medians it logs at
  # the end, and each frame's step time from its debug log.
  printf '0 set pt.target_spp 100000\n' >"$WORK/tracing.txt"
  printf '0 set pt.target_spp 1\n' >"$WORK/converged.txt"
  printf '0 set ao.filter full\n' >"$WORK/ao.txt"
  local case view
  for case in tracing converged ao; do
    view=pt
    [ $case = ao ] && view=ao
    if RUST_LOG=info,vkrt::viewer=debug step "viewer $case" 90 "$V" view --headless --width $VW --height $VH \
      --frames "$VF" --view $view --script "$WORK/$case.txt"; then
      local med steps
      med=$(sed -n 's/.*timing over \([0-9]*\) frames (median ms): \(.*\)/median of \1 frames (ms): \2/p' "$STEP_OUT" | tail -1)
      # Each frame's step (debug log); frames 0-4 apart, as the medians leave them out.
      steps=$(sed -n 's/.*frame \([0-9]*\): rss .* step \([0-9.]*\) ms.*/\1 \2/p' "$STEP_OUT" | awk '
        $1 == 0 {first = $2} $1 >= 5 {print $2} END {print "first", first}' | sort -g | awk '
        $1 == "first" {first = $2; next} {a[++n] = $1}
        END {
          if (!n) exit
          i50 = int(n * 0.50) + 1; i95 = int(n * 0.95) + 1; if (i95 > n) i95 = n
          printf "step ms over frames 5-%d: p50 %s, p95 %s, max %s; frame 0 %s ms", n + 4, a[i50], a[i95], a[n], first
        }')
      row "viewer headless $case, ${VW}x$VH $VF frames" "${med:-no timing line}; $steps" "$STEP_S"
    else
      row "viewer headless $case" "$(failed)" "$STEP_S"
    fi
  done

  # --- adaptive against uniform: a uniform reference of AREF spp (another seed); uniform at ASPP;
  # adaptive capped at ASPP; uniform at the adaptive render's mean spp (equal samples). Per-pixel
  # relMSE against the reference, and efficiency = (relMSE x time) of uniform over adaptive.
  local help
  help=$("$V" render --help 2>&1)
  if [[ $help != *--noise-threshold* ]]; then
    row "adaptive vs uniform" "n/a (this binary has no --noise-threshold)" "-"
  else
    local ab=${backends[0]:-auto}
    for scene in cornell "$helmet"; do
      label=$([ "$scene" = cornell ] && echo cornell || echo "$hname")
      local common=("$scene" --backend "$ab" --width "$AW" --height "$AW") pre="$WORK/adaptive-$label"
      # --time-limit: a slow scene's reference has fewer samples (its mean spp is reported).
      if ! step "reference $label" $((ATL + 30)) "$V" render "${common[@]}" --spp $AREF --seed 99 --time-limit $ATL -o "$pre-ref.exr"; then
        row "adaptive vs uniform, $label: reference $AREF spp" "$(failed)" "$STEP_S"
        continue
      fi
      local sref
      sref=$(python3 "$exrstat" mean "$pre-ref.exr" | sed -n 's/.*spp mean \([0-9.]*\).*/\1/p')
      local su ta tu tu2 ma mu mu2 spa st=$STEP_S
      # Compile both variants first (the driver's shader cache keeps them), so that neither
      # render's time holds a pipeline compile the other does not.
      step "warm-up $label" 60 "$V" render "$scene" --backend "$ab" --width 16 --height 16 --spp 4 --noise-threshold "$ATH" --min-spp 2 -o "$pre-warm.exr"
      st=$(calc "$st + $STEP_S")
      step "uniform $label" 60 "$V" render "${common[@]}" --spp $ASPP --seed 1 -o "$pre-uni.exr" && tu=$(render_secs "$STEP_OUT") || tu=""
      st=$(calc "$st + $STEP_S")
      [ -n "$tu" ] || { row "adaptive vs uniform, $label: uniform" "$(failed)" "$STEP_S"; continue; }
      step "adaptive $label" 60 "$V" render "${common[@]}" --spp $ASPP --noise-threshold "$ATH" --min-spp $AMIN --seed 1 -o "$pre-ada.exr" && ta=$(render_secs "$STEP_OUT") || ta=""
      st=$(calc "$st + $STEP_S")
      [ -n "$ta" ] || { row "adaptive vs uniform, $label: adaptive" "$(failed)" "$STEP_S"; continue; }
      spa=$(python3 "$exrstat" mean "$pre-ada.exr" | sed -n 's/.*spp mean \([0-9.]*\).*/\1/p')
      su=$(printf '%.0f' "${spa:-$ASPP}")
      [ "$su" -lt 1 ] && su=1
      step "uniform $label at $su spp" 60 "$V" render "${common[@]}" --spp "$su" --seed 1 -o "$pre-uni2.exr" && tu2=$(render_secs "$STEP_OUT") || tu2=""
      st=$(calc "$st + $STEP_S")
      mu=$(python3 "$exrstat" relmse "$pre-uni.exr" "$pre-ref.exr")
      ma=$(python3 "$exrstat" relmse "$pre-ada.exr" "$pre-ref.exr")
      mu2=$([ -n "$tu2" ] && python3 "$exrstat" relmse "$pre-uni2.exr" "$pre-ref.exr" || echo "-")
      local eff eff2=""
      eff=$(calc "$mu * $tu / ($ma * $ta)" %.2f)
      [ -n "$tu2" ] && eff2=$(calc "$mu2 * $tu2 / ($ma * $ta)" %.2f)
      row "adaptive vs uniform, $label ${AW}x$AW ($ab), T=$ATH min-spp $AMIN, ref ${sref:-?} spp" \
        "uniform $ASPP spp: relMSE $mu in $tu s; adaptive (max $ASPP, mean ${spa:-?} spp): relMSE $ma in $ta s; uniform $su spp: relMSE $mu2 in ${tu2:--} s; efficiency (relMSE x time, uniform / adaptive): $eff at $ASPP spp, ${eff2:--} at $su spp; EXR: $(python3 "$exrstat" header "$pre-ada.exr" | sed -n 's/^vkrt.adaptive: //p')" "$st"
    done
  fi

  local total=$((SECONDS - T0))
  TABLE+="| total | $([ "$local_mode" = 1 ] && echo "local (lavapipe), tiny sizes" || echo "GPU"), budget ${BUDGET}s | $total |"$'\n'
  printf '%s' "$TABLE" >"$outdir/gpu-check.md"
  {
    echo
    echo "== table"
    printf '%s' "$TABLE"
  } >>"$LOG"
  echo
  printf '%s' "$TABLE"
  echo
  echo "gpu-check: table in $outdir/gpu-check.md, full log in $LOG"
  # The unpacked bundle is 70 MB; without OUT the rest (images, step outputs) stays for a look.
  rm -rf "$WORK/bundle"
  [ -z "${OUT:-}" ] || rm -rf "$WORK"
}

case "${1:-}" in
  prepare) prepare ;;
  run)
    local_mode=${GPU_CHECK_LOCAL:-0}
    [ "${2:-}" = --local ] && local_mode=1
    run_check "$local_mode"
    ;;
  *) usage ;;
esac
