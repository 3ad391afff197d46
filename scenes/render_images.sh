#!/usr/bin/env bash
# Renders the README's pictures of the scenes in scenes/ into scenes/images/.
# Usage: bash scenes/render_images.sh [extra render flags]
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q
r() { ./target/release/prism render "$@" -q; }
mkdir -p scenes/images
for s in scenes/*.toml; do
  name=$(basename "$s" .toml)
  case "$name" in
    newton_prism)
      r "$s" -o scenes/images/newton_prism.png --width 480 --height 270 "$@"
      r "$s" -o scenes/images/newton_prism_rgb.png --width 480 --height 270 --mode rgb "$@" ;;
    depth_series)
      for d in 3 5 100; do r "$s" -o "scenes/images/depth_series_$d.png" --width 320 --height 214 --depth "$d" "$@"; done ;;
    tori|polygons|implicit|sphereflake)
      r "$s" -o "scenes/images/$name.png" --width 480 --height 360 "$@" ;;
    fresnel_series|quadrics|superquadrics|ratioquadrics)
      r "$s" -o "scenes/images/$name.png" "$@" ;;
    forest)
      r "$s" -o scenes/images/forest.png --width 640 --height 360 --spp 4 "$@" ;;
    *)
      r "$s" -o "scenes/images/$name.png" --width 480 --height 300 "$@" ;;
  esac
done
# The camera room: each file sets its own size (480×360, 360×360 fisheyes, 480×240 panoramas).
for s in scenes/cameras/*.toml; do
  r "$s" -o "scenes/images/camera_$(basename "$s" .toml).png" "$@"
done
# The peers' benchmark scenes (README "Scenes"), at 320×240 with their own samples per pixel.
for s in scenes/peers/*.toml; do
  r "$s" -o "scenes/images/peers_$(basename "$s" .toml).png" --width 320 --height 240 "$@"
done
# Ray trees (README "Ray trees").
t() { ./target/release/prism tree "$@"; }
t scenes/whitted1980.toml --pixel 300,300 -o scenes/images/tree_whitted1980.png
t scenes/whitted1980.toml --pixel 300,300 --view side -o scenes/images/tree_whitted1980_side.png
for ext in svg png; do
  t scenes/newton_prism.toml --pixel 477,270 --width 960 --height 540 --view top -o "scenes/images/tree_newton_prism_top.$ext"
done
