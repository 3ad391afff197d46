#!/usr/bin/env bash
# A profile-guided (PGO) build of prism: target/pgo/release/prism.
#
#   bash benches/pgo.sh [--install]
#
# Three steps: an instrumented build (target/pgo-gen), training renders of the
# repository's own scenes in both modes at 320x240 (the profile counts which branches and
# calls are hot), and the release build again with that profile, which lets the compiler
# lay out and inline the hot paths of the walk, the shapes' tests and the shading as the
# renders take them. The images are the same bytes as a plain `cargo build --release`
# gives (PGO changes no floating-point operation); the renders are 2-14 % faster (README,
# "Benchmarks"). `benches/peers.sh --pgo` measures this binary.
#
# It needs llvm-profdata of the LLVM that rustc uses: LLVM_PROFDATA, else the one of
# rustup's `llvm-tools` component (--install adds it: `rustup component add llvm-tools`).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
INSTALL=0
while [ $# -gt 0 ]; do
  case "$1" in
    --install) INSTALL=1 ;;
    -h|--help) sed -n '2,15p' "$0"; exit 0 ;;
    *) echo "pgo.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
  shift
done

host=$(rustc -vV | sed -n 's/^host: //p')
tools="$(rustc --print sysroot)/lib/rustlib/$host/bin"
if [ -z "${LLVM_PROFDATA:-}" ] && [ ! -x "$tools/llvm-profdata" ] && [ "$INSTALL" = 1 ]; then
  rustup component add llvm-tools
fi
PROFDATA=${LLVM_PROFDATA:-$tools/llvm-profdata}
if [ ! -x "$PROFDATA" ]; then
  echo "pgo.sh: no llvm-profdata at $PROFDATA (rustup component add llvm-tools, or --install, or set LLVM_PROFDATA)" >&2
  exit 1
fi

PROFILES=$ROOT/target/pgo-profiles
rm -rf "$PROFILES"
mkdir -p "$PROFILES"
echo "pgo.sh: instrumented build (target/pgo-gen)" >&2
RUSTFLAGS="-Cprofile-generate=$PROFILES" cargo build --release -q --bin prism --target-dir "$ROOT/target/pgo-gen"
GEN=$ROOT/target/pgo-gen/release/prism
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
echo "pgo.sh: training renders" >&2
train() { "$GEN" render "$@" --width 320 --height 240 --threads 2 -q -o "$OUT/train.png"; }
for mode in rgb spectral; do
  train scenes/whitted1980.toml --mode "$mode"
  train scenes/peers/glass_nodisp.toml --mode "$mode"
  train scenes/peers/scene_a.toml --spp 4 --mode "$mode"
done
train scenes/peers/glass.toml --mode spectral --wavelengths 8
train scenes/peers/primitives.toml
train scenes/sphereflake.toml --mode rgb --spp 1
train scenes/dispersion.toml
train scenes/showcase.toml
"$PROFDATA" merge -o "$PROFILES/merged.profdata" "$PROFILES"/*.profraw
echo "pgo.sh: optimised build (target/pgo)" >&2
RUSTFLAGS="-Cprofile-use=$PROFILES/merged.profdata" cargo build --release -q --bin prism --target-dir "$ROOT/target/pgo"
echo "$ROOT/target/pgo/release/prism"
