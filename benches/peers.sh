#!/usr/bin/env bash
# prism measured beside its peers in one run (issue 6, "Benchmarks"); writes the markdown
# tables to benches/results/peers.md (README.md, "Benchmarks", copies them).
#
#   bash benches/peers.sh [--install] [--pgo] [--runs N] [--skip povray,mitsuba,embree,cost,scaling]
#
# Peers (set up in ../shared/peers, PEERS_DIR to override):
#   POV-Ray 3.7   Debian `povray`             sphereflake, primitives, glass (7-band dispersion)
#   Mitsuba 3     PyPI `mitsuba` (+ Debian `libllvm19` for llvm_ad_spectral), Scene A at 16 spp
#   Embree 3      Debian `libembree-dev`, gcc: benches/peers/embree_rays.c vs benches/bvh_rays.rs
# Nothing is installed unless --install is given: a missing peer is named and its section
# skipped. --install runs apt-get for the Debian packages and creates a Python venv with
# mitsuba in MITSUBA_VENV (default ~/.cache/prism-peers-venv); MITSUBA_PYTHON picks any
# python that can `import mitsuba` instead.
#
# Every comparison alternates the two programs RUNS times (default 3) and takes medians;
# figures are ratios of runs made minutes apart on the same (shared, noisy) machine. POV-Ray
# is compared on its own "Trace Time", prism on its `--stats` time (both leave out parsing
# and building the bounding hierarchy); both use 2 threads, 640x480, 1 sample per pixel.
# prism is the plain `cargo build --release` binary, or with --pgo the profile-guided one
# that benches/pgo.sh builds (the renders' rows; the BVH benchmark is always the plain
# build).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
PEERS_DIR=${PEERS_DIR:-$ROOT/../shared/peers}
RUNS=3
INSTALL=0
PGO=0
SKIP=""
while [ $# -gt 0 ]; do
  case "$1" in
    --install) INSTALL=1 ;;
    --pgo) PGO=1 ;;
    --runs) RUNS=$2; shift ;;
    --skip) SKIP=$2; shift ;;
    -h|--help) sed -n '2,22p' "$0"; exit 0 ;;
    *) echo "peers.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
  shift
done
skip() { [[ ",$SKIP," == *",$1,"* ]]; }

LLVM19=/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1
MITSUBA_VENV=${MITSUBA_VENV:-$HOME/.cache/prism-peers-venv}
if [ "$INSTALL" = 1 ]; then
  apt-get install -y povray libembree-dev embree-tools libllvm19 gcc
  if [ -z "${MITSUBA_PYTHON:-}" ]; then
    python3 -m venv "$MITSUBA_VENV" && "$MITSUBA_VENV/bin/pip" install -q mitsuba numpy
  fi
fi
MITSUBA_PYTHON=${MITSUBA_PYTHON:-$MITSUBA_VENV/bin/python}

missing=()
have_povray=1; have_embree=1; have_mitsuba=1
command -v povray >/dev/null || { missing+=("povray (Debian package povray)"); have_povray=0; }
{ command -v gcc >/dev/null && [ -f /usr/include/embree3/rtcore.h ]; } \
  || { missing+=("Embree 3 + gcc (Debian packages libembree-dev gcc)"); have_embree=0; }
[ -f "$LLVM19" ] || { missing+=("LLVM 19 for Mitsuba's llvm variants (Debian package libllvm19)"); have_mitsuba=0; }
{ [ -x "$MITSUBA_PYTHON" ] && "$MITSUBA_PYTHON" -c 'import mitsuba' 2>/dev/null; } \
  || { missing+=("Mitsuba 3 (pip install mitsuba numpy, in MITSUBA_VENV=$MITSUBA_VENV or MITSUBA_PYTHON)"); have_mitsuba=0; }
[ -d "$PEERS_DIR/povray" ] || { missing+=("the peer scenes in PEERS_DIR=$PEERS_DIR"); have_povray=0; have_mitsuba=0; }
for m in "${missing[@]}"; do echo "peers.sh: missing $m; its section is skipped (--install installs it)" >&2; done

cargo build --release -q
cargo build --release -q --bench bvh_rays
PRISM=$ROOT/target/release/prism
BUILD="plain \`cargo build --release\`"
if [ "$PGO" = 1 ]; then
  PRISM=$(bash benches/pgo.sh $([ "$INSTALL" = 1 ] && echo --install) | tail -1)
  BUILD="profile-guided (\`benches/pgo.sh\`)"
fi
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
OUT=$ROOT/benches/results/peers.md
mkdir -p "$(dirname "$OUT")"
MD=$WORK/peers.md

median() { tr ' ' '\n' | grep -v '^$' | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
ratio() { awk -v a="$1" -v b="$2" 'BEGIN {printf "%.2f", a / b}'; }
le() { awk -v a="$1" -v b="$2" 'BEGIN {exit !(a <= b + 1e-12)}'; }
verdict() { if le "$1" "$2"; then echo "met"; else echo "**not met**"; fi; }
ge_verdict() { if le "$2" "$1"; then echo "met"; else echo "**not met**"; fi; }
# prism's trace time (s) of one render; extra flags follow the scene
prism_time() {
  local scene=$1; shift
  "$PRISM" render "$scene" -o "$WORK/prism.png" --stats -q "$@" 2>&1 | sed -n 's/^time: \([0-9.]*\) s.*/\1/p'
}
# POV-Ray's trace time (s) of one render; extra options follow the scene
pov_time() {
  local scene=$1; shift
  (cd "$WORK/pov" && povray -D +WT2 +W640 +H480 +FN -A "$@" +I"$scene" +O"$WORK/pov.png" 2>&1) | tr '\r' '\n' \
    | sed -n 's/.*Trace Time:.*(\([0-9.]*\) seconds).*/\1/p' | head -1
}

{
  echo "<!-- written by benches/peers.sh; rerun it rather than editing -->"
  echo "Measured $(date -u '+%Y-%m-%d %H:%M UTC') on $(nproc) vCPU ($(sed -n 's/^model name\s*: //p' /proc/cpuinfo | head -1)),"
  echo "load average before the run: $(cut -d' ' -f1-3 /proc/loadavg). Command: \`bash benches/peers.sh$([ "$PGO" = 1 ] && echo ' --pgo') --runs $RUNS\`."
  echo "prism: the $BUILD build."
  echo "Medians of $RUNS alternating runs; 2 threads, 640×480, 1 sample per pixel unless a row says otherwise."
  [ ${#missing[@]} -eq 0 ] || printf -- '- not run, missing: %s\n' "${missing[@]}"
  echo
} > "$MD"

# ---------------------------------------------------------------- POV-Ray
if [ "$have_povray" = 1 ] && ! skip povray; then
  mkdir -p "$WORK/pov"
  cp "$PEERS_DIR"/povray/*.pov "$PEERS_DIR"/povray/*.inc "$WORK/pov/"
  P2=(--width 640 --height 480 --spp 1 --threads 2)
  # name | POV-Ray scene | POV-Ray options | prism scene | prism flags | goal (prism/POV at most)
  JOBS=(
    "sphereflake (level 4, 7381 spheres), RGB|sphereflake.pov||scenes/sphereflake.toml|--mode rgb|0.3333"
    "primitives, RGB|primitives.pov|Declare=CAM=0|scenes/peers/primitives.toml|--mode rgb|0.3333"
    "glass, no dispersion, RGB|glass_dispersion.pov|Declare=DISP=1.0|scenes/peers/glass_nodisp.toml|--mode rgb|0.3333"
    "glass, dispersion: POV-Ray 7 bands, prism 8 wavelengths split exactly|glass_dispersion.pov||scenes/peers/glass.toml|--mode spectral --wavelengths 8|0.5"
  )
  declare -A PT QT
  for r in $(seq "$RUNS"); do
    for j in "${!JOBS[@]}"; do
      IFS='|' read -r name pscene popt scene flags goal <<< "${JOBS[$j]}"
      # shellcheck disable=SC2086
      PT[$j]+="$(pov_time "$pscene" $popt) "
      # shellcheck disable=SC2086
      QT[$j]+="$(prism_time "$scene" "${P2[@]}" $flags) "
    done
  done
  {
    echo "### prism against POV-Ray $(povray --version 2>&1 | grep -m1 -o '3\.[0-9.]*[a-z.]*' || true)"
    echo
    echo "| scene | POV-Ray trace s | prism s | prism / POV-Ray | goal | |"
    echo "|---|---|---|---|---|---|"
    for j in "${!JOBS[@]}"; do
      IFS='|' read -r name pscene popt scene flags goal <<< "${JOBS[$j]}"
      p=$(echo "${PT[$j]}" | median); q=$(echo "${QT[$j]}" | median); x=$(ratio "$q" "$p")
      g=$( [ "$goal" = 0.5 ] && echo "≤ 1/2" || echo "≤ 1/3" )
      echo "| $name | $p | $q | $x | $g | $(verdict "$x" "$goal") |"
    done
    echo
  } >> "$MD"
fi

# ---------------------------------------------------------------- Mitsuba 3
if [ "$have_mitsuba" = 1 ] && ! skip mitsuba; then
  mkdir -p "$WORK/mi"
  cp "$PEERS_DIR"/mitsuba/scene_mi.py "$PEERS_DIR"/mitsuba/bench_mi.py "$WORK/mi/"
  declare -A MS
  for r in $(seq "$RUNS"); do
    # bench_mi.py: one warm-up (JIT) and the median of 3 renders of Scene A, 2 threads here
    m=$(cd "$WORK/mi" && DRJIT_LIBLLVM_PATH=$LLVM19 "$MITSUBA_PYTHON" bench_mi.py llvm_ad_spectral 16 2>/dev/null \
        | sed -n 's/.*"median_s": \([0-9.e-]*\).*/\1/p')
    MS[mi]+="$m "
    for mode in rgb spectral; do
      MS[$mode]+="$(prism_time scenes/peers/scene_a.toml --spp 16 --threads 2 --mode "$mode") "
    done
  done
  mv=$("$MITSUBA_PYTHON" -c 'import mitsuba; print(mitsuba.__version__)')
  mi=$(echo "${MS[mi]}" | median | awk '{printf "%.3f", $1}'); rgb=$(echo "${MS[rgb]}" | median); spe=$(echo "${MS[spectral]}" | median)
  msps() { awk -v t="$1" 'BEGIN {printf "%.2f", 640 * 480 * 16 / t / 1e6}'; }
  {
    echo "### prism against Mitsuba $mv (\`llvm_ad_spectral\`, path tracer), Scene A, 16 spp"
    echo
    echo "| renderer | s | Msamples/s | / Mitsuba | goal ≥ 1 | |"
    echo "|---|---|---|---|---|---|"
    echo "| Mitsuba 3 llvm_ad_spectral | $mi | $(msps "$mi") | 1 | | |"
    for mode in rgb spectral; do
      t=$([ $mode = rgb ] && echo "$rgb" || echo "$spe"); x=$(ratio "$mi" "$t")
      echo "| prism, $mode mode | $t | $(msps "$t") | $x | ≥ 1 | $(ge_verdict "$x" 1) |"
    done
    echo
  } >> "$MD"
fi

# ---------------------------------------------------------------- Embree 3
if [ "$have_embree" = 1 ] && ! skip embree; then
  gcc -O3 -march=native -fopenmp benches/peers/embree_rays.c -lembree3 -lm -o "$WORK/embree_rays"
  # Alternated like the other peers: each run is one timed pass of prism's walk (after its
  # warm-up pass) and then one of Embree's, on the rays the first run dumped, so a slow
  # spell of the machine falls on one pair; the ratio is the median of the runs' ratios.
  for r in $(seq 1 "$RUNS"); do
    dump=(); [ "$r" = 1 ] && dump=(--dump "$WORK/rays.bin")
    cargo bench -q --bench bvh_rays -- --reps 1 "${dump[@]}" > "$WORK/prism_rays.$r.txt"
    "$WORK/embree_rays" "$WORK/rays.bin" 1 1,2 > "$WORK/embree_rays.$r.txt"
  done
  cp "$WORK/prism_rays.1.txt" "$WORK/prism_rays.txt"; cp "$WORK/embree_rays.1.txt" "$WORK/embree_rays.txt"
  get() { sed -n "s/^threads=$2 $3 *median *\([0-9.]*\).*/\1/p" "$1"; }
  # per (threads, set): the runs' prism and Embree figures, and the median of their ratios
  runs_of() { for r in $(seq 1 "$RUNS"); do get "$WORK/$1_rays.$r.txt" "$2" "$3"; done | tr '\n' ' '; }
  paired() {
    for r in $(seq 1 "$RUNS"); do
      ratio "$(get "$WORK/prism_rays.$r.txt" "$1" "$2")" "$(get "$WORK/embree_rays.$r.txt" "$1" "$2")"; echo
    done | median
  }
  {
    echo "### prism's BVH against Embree 3 (\`rtcIntersect1\` / \`rtcOccluded1\`), Mrays/s"
    echo
    echo "Same mesh, same rays (benches/bvh_rays.rs writes them, benches/peers/embree_rays.c reads them):"
    echo "$(head -1 "$WORK/prism_rays.txt" | sed 's/^prism: //'). Embree: $(head -1 "$WORK/embree_rays.txt" | sed 's/.*; //')."
    echo
    echo "Medians of $RUNS alternating runs (prism, then Embree); the ratio is the median of the runs' own ratios."
    echo
    echo "| rays | threads | prism | Embree | prism / Embree | goal ≥ 0.5 |"
    echo "|---|---|---|---|---|---|"
    for set in primary incoh_in incoh_box occl_in; do
      for t in 1 2; do
        p=$(runs_of prism $t $set | median); e=$(runs_of embree $t $set | median); x=$(paired $t $set)
        echo "| $set | $t | $p | $e | $x | $(ge_verdict "$x" 0.5) |"
      done
    done
    echo
    echo "primary: 640×480 pinhole rays in 8×8 tiles (coherent); incoh_in: 1 M random rays from inside the sphere (all hit);"
    echo "incoh_box: 1 M random rays from the cube [−2, 2]³; occl_in: the incoh_in rays as shadow (any-hit) queries."
    echo
  } >> "$MD"
fi

# ---------------------------------------------------------------- what a scene does not need
if ! skip cost; then
  # Both ratios are of two prism renders of a fraction of a second: three times the runs,
  # each a pair rendered back to back, and the ratio the median of the pairs' own ratios
  # (a slow spell of the machine then falls on both renders of a pair).
  COST_RUNS=$((3 * RUNS))
  declare -A C
  for r in $(seq "$COST_RUNS"); do
    w_rgb=$(prism_time scenes/whitted1980.toml --threads 2 --mode rgb)
    w_spe=$(prism_time scenes/whitted1980.toml --threads 2 --mode spectral)
    g_nod=$(prism_time scenes/peers/glass_nodisp.toml --threads 2 --mode spectral --wavelengths 8)
    g_dis=$(prism_time scenes/peers/glass.toml --threads 2 --mode spectral --wavelengths 8)
    C[w_rgb]+="$w_rgb "; C[w_spe]+="$w_spe "; C[g_nod]+="$g_nod "; C[g_dis]+="$g_dis "
    C[x1]+="$(ratio "$w_spe" "$w_rgb") "; C[x2]+="$(ratio "$g_dis" "$g_nod") "
  done
  wr=$(echo "${C[w_rgb]}" | median); ws=$(echo "${C[w_spe]}" | median)
  gn=$(echo "${C[g_nod]}" | median); gd=$(echo "${C[g_dis]}" | median)
  x1=$(echo "${C[x1]}" | median); x2=$(echo "${C[x2]}" | median)
  span() { echo "$1" | tr ' ' '\n' | grep -v '^$' | sort -g | awk 'NR == 1 {a = $1} {b = $1} END {print a "–" b}'; }
  {
    echo "### The cost of what a scene does not need (prism)"
    echo
    echo "Medians of $COST_RUNS alternated pairs; the ratio is the median of the pairs' own ratios (ranges $(span "${C[x1]}") and $(span "${C[x2]}"))."
    echo
    echo "| comparison | s | s | ratio | goal | |"
    echo "|---|---|---|---|---|---|"
    echo "| whitted1980: spectral (8 wavelengths) / RGB | $ws | $wr | $x1 | ≤ 1.25 | $(verdict "$x1" 1.25) |"
    echo "| glass: exact dispersion / no dispersion (both spectral, 8 wavelengths) | $gd | $gn | $x2 | ≤ 3 | $(verdict "$x2" 3) |"
    echo
  } >> "$MD"
fi

# ---------------------------------------------------------------- scaling
if ! skip scaling; then
  SF=scenes/sphereflake.toml
  declare -A S
  for r in $(seq "$RUNS"); do
    S[t1]+="$(prism_time $SF --width 640 --height 480 --spp 1 --threads 1) "
    S[t2]+="$(prism_time $SF --width 640 --height 480 --spp 1 --threads 2) "
  done
  t1=$(echo "${S[t1]}" | median); t2=$(echo "${S[t2]}" | median)
  {
    echo "### Scaling (prism, sphereflake)"
    echo
    echo "Threads: 1 thread $t1 s, 2 threads $t2 s: speed-up $(ratio "$t1" "$t2")× (ideal 2)."
    echo
    echo "| image | pixels | s | µs per pixel |"
    echo "|---|---|---|---|"
    for wh in "320 240" "640 480" "1280 960"; do
      read -r w h <<< "$wh"
      t=$(prism_time $SF --width "$w" --height "$h" --spp 1 --threads 2)
      echo "| ${w}×${h} | $((w * h)) | $t | $(awk -v t="$t" -v n=$((w * h)) 'BEGIN {printf "%.2f", t / n * 1e6}') |"
    done
    echo
    echo "| sphereflake level | spheres N | load + build s | trace s | trace s / log2 N |"
    echo "|---|---|---|---|---|"
  } >> "$MD"
  : > "$WORK/fit.txt"
  for level in 2 3 4 5 6; do
    # the compact form (shape "spheres" and a list file): the same objects and image, read
    # without a TOML table per sphere (level 6's 600 000 tables take 11 s and 2 GB to parse)
    python3 scenes/gen_sphereflake.py --level $level --list -o "$WORK/sf$level.toml" > /dev/null
    n=$(grep -vc '^#' "$WORK/sf$level.spheres.txt")
    t0=$(date +%s.%N)
    t=$(prism_time "$WORK/sf$level.toml" --width 640 --height 480 --spp 1 --threads 2)
    wall=$(awk -v a="$t0" -v b="$(date +%s.%N)" -v t="$t" 'BEGIN {printf "%.3f", b - a - t}')
    echo "$n $t $wall $(awk -v n="$n" 'BEGIN {print n * log(n), log(n)}')" >> "$WORK/fit.txt"
    echo "| $level | $n | $wall | $t | $(awk -v t="$t" -v n="$n" 'BEGIN {printf "%.4f", t / (log(n) / log(2))}') |" >> "$MD"
  done
  # least-squares slope of log(time) against log(N): time ~ N^k
  fit() { awk -v c="$1" '{x = log($1); y = log($c); sx += x; sy += y; sxx += x * x; sxy += x * y; n++}
           END {printf "%.2f", (n * sxy - sx * sy) / (n * sxx - sx * sx)}' "$WORK/fit.txt"; }
  {
    echo
    echo "Fitted exponents k of time ∝ N^k over levels 2–6: trace time k = $(fit 2), load + build k = $(fit 3);"
    echo "over the same N, N·log N has k = $(fit 4) and log N has k = $(fit 5). The trace (fixed rays) should grow"
    echo "like log N, the build like N·log N: both at or below those are the goal \"N·log N or better\"."
    echo
  } >> "$MD"
fi

mv "$MD" "$OUT.tmp" && mv "$OUT.tmp" "$OUT"
cat "$OUT"
