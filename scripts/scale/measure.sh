#!/usr/bin/env bash
# vkrt at scale (issue 19): generates the scale scenes with tools/scene-gen, renders each once
# with `vkrt render SCENE --width 128 --height 128 --spp 4 -o OUT.exr` under GNU time, and prints
# a markdown table (also written to DIR/results.md): triangles, file size, wall time, max RSS,
# the load/upload/memory numbers vkrt prints on its `vkrt: timings: ...` line, and Mrays/s from
# its summary line.
#
# Usage: scripts/scale/measure.sh [options] [DIR]          DIR defaults to /tmp/vkrt-scale
#   --scenes LIST     comma-separated subset of hf1m,hf4m,hf16m,inst,tex (default: all)
#   --textures N,S    a texture scene of N textures of S x S texels; repeatable
#                     (default: 100,4096, i.e. 6.7 GB of RGBA8 once decoded)
#   --instances N     nodes in the instance scene (default 100000)
#   --vkrt PATH       the vkrt binary (default target/release/vkrt, else target/debug/vkrt)
#   --scene-gen PATH  the scene-gen binary (default: build it, target/release/scene-gen)
#   --reuse           keep scenes already in DIR (a scene's name carries its parameters)
#   --no-mem-check    render even where the memory estimate exceeds MemAvailable
#
# Each scene is skipped, with a note in the table, when a rough estimate of the memory its
# render needs (lavapipe's device memory is host memory) exceeds 90% of MemAvailable, or its
# files would not fit on DIR's disk: better a skipped row than a machine pushed into the OOM
# killer. The estimates are rough upper bounds from measured runs (see mem_estimate below).
#
# Needs GNU time as /usr/bin/time (Debian: `apt-get install -y time`); scripts/setup.sh does not
# install it. Needs cargo to build scene-gen (release), and a built vkrt.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
dir=/tmp/vkrt-scale
scenes=hf1m,hf4m,hf16m,inst,tex
textures=()
instances=100000
vkrt=
gen=
reuse=0
mem_check=1

while [[ $# -gt 0 ]]; do
    case $1 in
        --scenes) scenes=$2; shift 2 ;;
        --textures) textures+=("$2"); shift 2 ;;
        --instances) instances=$2; shift 2 ;;
        --vkrt) vkrt=$2; shift 2 ;;
        --scene-gen) gen=$2; shift 2 ;;
        --reuse) reuse=1; shift ;;
        --no-mem-check) mem_check=0; shift ;;
        -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
        -*) echo "measure.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
        *) dir=$1; shift ;;
    esac
done
[[ ${#textures[@]} -gt 0 ]] || textures=("100,4096")

if ! /usr/bin/time -V >/dev/null 2>&1 && ! /usr/bin/time --version >/dev/null 2>&1; then
    echo "measure.sh: GNU time is missing: apt-get install -y time" >&2
    exit 1
fi
if [[ -z $vkrt ]]; then
    if [[ -x $root/target/release/vkrt ]]; then vkrt=$root/target/release/vkrt
    elif [[ -x $root/target/debug/vkrt ]]; then vkrt=$root/target/debug/vkrt
    else echo "measure.sh: no vkrt binary: cargo build --release --bin vkrt (or give --vkrt)" >&2; exit 1
    fi
fi
[[ -x $vkrt ]] || { echo "measure.sh: $vkrt is not executable" >&2; exit 1; }

mkdir -p "$dir"
dir=$(cd "$dir" && pwd)
log() { echo "measure.sh: $*" >&2; }

if [[ -z $gen ]]; then
    log "building scene-gen (release)"
    (cd "$root" && cargo build --release -p scene-gen --quiet)
    gen=$root/target/release/scene-gen
fi

# --- memory and disk estimates -------------------------------------------------------------
mib=$((1024 * 1024))
# Bytes a render of the scene is expected to need at its peak, deliberately generous: a fixed
# ~1 GiB (driver, pipelines, images) plus a per-element cost, from the peaks measured in issue
# 19 (16M triangles: 2.8 GiB; 25 textures of 4096^2: 3.9 GiB) with a margin. Per triangle: the
# imported copy, the device's vertices and indices and lavapipe's BVH (host memory), 250 bytes.
# Per instance: 4 KiB. Per texel: RGBA8 held by the importer, and with mip maps (4/3) as the
# device's image, 11 bytes.
mem_estimate() { # kind count [size]
    case $1 in
        hf) echo $((1024 * mib + $2 * 250)) ;;
        inst) echo $((1024 * mib + $2 * 4096)) ;;
        tex) echo $((1024 * mib + $2 * $3 * $3 * 11)) ;;
    esac
}
# Bytes of the scene's files: 24 per triangle; PNGs at most the raw RGB (3 per texel).
disk_estimate() {
    case $1 in
        hf) echo $(($2 * 24)) ;;
        inst) echo $(($2 * 300)) ;;
        tex) echo $(($2 * $3 * $3 * 3)) ;;
    esac
}
mem_available() { awk '/^MemAvailable:/ { printf "%.0f\n", $2 * 1024 }' /proc/meminfo; }
disk_available() { df -B1 --output=avail "$dir" | tail -1 | tr -d ' '; }
gib() { awk -v b="$1" 'BEGIN { printf "%.1f GiB", b / 2^30 }'; }

# --- parsing --------------------------------------------------------------------------------
# The first number after KEY on LINE, converted to seconds (s, ms) or MiB (MiB, GiB, KiB, MB).
field() { # line key unit
    local m
    m=$(grep -oP "(?i)\\b$2\\s*[:=]?\\s*\\K[0-9]+(\\.[0-9]+)?\\s*[a-z]*" <<<"$1" | head -1) || true
    [[ -n $m ]] || return 0
    awk -v m="$m" -v want="$3" 'BEGIN {
        n = m + 0; u = m; sub(/^[0-9.]+[ ]*/, "", u); u = tolower(u)
        if (want == "s") { if (u == "ms") n /= 1000; else if (u == "us" || u == "µs") n /= 1e6 }
        else { if (u == "gib" || u == "gb") n *= 1024; else if (u == "kib" || u == "kb") n /= 1024 }
        printf (want == "s" ? "%.3f" : "%.1f"), n
    }'
}
# GNU time's "h:mm:ss" or "m:ss.ss" as seconds.
clock_seconds() {
    awk -F: '{ s = 0; for (i = 1; i <= NF; i++) s = s * 60 + $i; printf "%.2f", s }' <<<"$1"
}

# --- the scenes -----------------------------------------------------------------------------
rows=()
header="| scene | triangles | file size | wall (s) | max RSS (MiB) | load (s) | upload (s) | blas (s) | tlas (s) | first frame (s) | vkrt peak RSS (MiB) | RSS after upload (MiB) | device (MiB) | Mrays/s | notes |"
rule="|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"

# run NAME KIND COUNT SIZE: generate, check, render, add a row.
run() {
    local name=$1 kind=$2 count=$3 size=${4:-0}
    local scene gen_args
    case $kind in
        hf) scene=$dir/$name.glb; gen_args=(heightfield --triangles "$count" -o "$scene") ;;
        inst) scene=$dir/$name.glb; gen_args=(instances --count "$count" -o "$scene") ;;
        tex) scene=$dir/$name/scene.gltf; gen_args=(textures --count "$count" --size "$size" -o "$dir/$name") ;;
    esac
    local need avail
    need=$(mem_estimate "$kind" "$count" "$size")
    avail=$(mem_available)
    if [[ $mem_check == 1 && $need -gt $((avail * 9 / 10)) ]]; then
        log "$name: skipped: needs about $(gib "$need"), MemAvailable $(gib "$avail")"
        rows+=("| $name | | | | | | | | | | | | | | skipped: estimate $(gib "$need") > 90% of MemAvailable $(gib "$avail") |")
        return
    fi
    local summary=$dir/$name.gen
    if [[ $reuse == 1 && -s $summary && -e $scene ]]; then
        log "$name: reusing $scene"
    else
        local disk
        disk=$(disk_estimate "$kind" "$count" "$size")
        if [[ $disk -gt $(disk_available) ]]; then
            rows+=("| $name | | | | | | | | | | | | | | skipped: files need about $(gib "$disk"), disk has $(gib "$(disk_available)") |")
            return
        fi
        log "$name: generating: scene-gen ${gen_args[*]}"
        "$gen" "${gen_args[@]}" >"$summary"
    fi
    local line triangles unique bytes
    line=$(grep '^scene-gen: wrote' "$summary" | tail -1)
    triangles=$(grep -oP '[0-9]+(?= triangles)' <<<"$line")
    unique=$(grep -oP '[0-9]+(?= unique)' <<<"$line")
    [[ $unique == "$triangles" ]] || triangles="$triangles ($unique unique)"
    if [[ $kind == tex ]]; then bytes=$(du -sb "$dir/$name" | cut -f1); else bytes=$(stat -c %s "$scene"); fi

    log "$name: rendering with $vkrt (MemAvailable $(gib "$(mem_available)"), estimate $(gib "$need"))"
    local out=$dir/$name rc=0
    /usr/bin/time -v -o "$out.time" "$vkrt" render "$scene" --width 128 --height 128 --spp 4 \
        -o "$out.exr" >"$out.out" 2>"$out.err" || rc=$?
    local wall rss timings summary_line notes=""
    wall=$(clock_seconds "$(grep -oP 'Elapsed \(wall clock\) time.*: \K[0-9:.]+' "$out.time" || echo 0)")
    rss=$(awk '/Maximum resident set size/ { printf "%.1f", $NF / 1024 }' "$out.time")
    timings=$(grep -i 'timings:' "$out.out" | tail -1 || true)
    summary_line=$(grep -P '^vkrt: .* spp in ' "$out.out" | tail -1 || true)
    if [[ $rc != 0 ]]; then
        notes="vkrt exit $rc: $(grep -v '^\s*$' "$out.err" | tail -1 | cut -c1-120 | tr '|' '/')"
    fi
    [[ -n $timings ]] || notes="${notes:+$notes; }no timings line"
    # Times before "memory:", memory after it ("upload" is in both halves).
    local t=${timings%%memory:*} m=
    [[ $timings != *memory:* ]] || m=${timings#*memory:}
    rows+=("| $name | $triangles | $(awk -v b="$bytes" 'BEGIN { printf "%.1f MiB", b / 2^20 }') | $wall | $rss \
| $(field "$t" load s) | $(field "$t" upload s) | $(field "$t" blas s) \
| $(field "$t" tlas s) | $(field "$t" 'first frame' s) | $(field "$m" 'peak rss' m) \
| $(field "$m" 'rss after upload' m) | $(field "$m" device m) \
| $(grep -oP '[0-9.]+(?=\s*Mrays/s)' <<<"$summary_line" || true) | $notes |")
    log "$name: done in $wall s, max RSS $rss MiB${notes:+ ($notes)}"
}

IFS=, read -ra wanted <<<"$scenes"
for s in "${wanted[@]}"; do
    case $s in
        hf1m) run hf-1M hf 1000000 ;;
        hf4m) run hf-4M hf 4000000 ;;
        hf16m) run hf-16M hf 16000000 ;;
        inst) run "inst-$instances" inst "$instances" ;;
        tex)
            for t in "${textures[@]}"; do
                IFS=, read -r n size <<<"$t"
                run "tex-${n}x$size" tex "$n" "$size"
            done
            ;;
        *) echo "measure.sh: unknown scene $s (hf1m, hf4m, hf16m, inst, tex)" >&2; exit 2 ;;
    esac
done

{
    echo "vkrt: $vkrt ($(date -r "$vkrt" '+%F %T')); $(nproc) cores, $(awk '/^MemTotal:/ { printf "%.1f GiB", $2 / 2^20 }' /proc/meminfo); render 128x128, 4 spp"
    echo
    echo "$header"
    echo "$rule"
    printf '%s\n' "${rows[@]}"
} | tee "$dir/results.md"
