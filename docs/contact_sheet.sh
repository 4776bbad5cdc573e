#!/usr/bin/env bash
# Regenerates docs/images/contact_sheet.png: each shared real scene as beauty | albedo | N, one row
# a scene, so a reader sees textured assets rendered with their textures. Needs ../shared and a
# built build/bin/obscura; uses oiiotool (openimageio-tools, in the Makefile's packages).
#   docs/contact_sheet.sh [BUILD]    (from the repo root)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
shared=../shared/scenes
[ -d "$shared" ] || { echo "contact_sheet: $shared is absent" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
size=240x160
# name|file|flags: SimpleDolly's only camera is orthographic, which the screen-space AO methods
# refuse, so every row uses the default (no AO) frame.
scenes=(
  "DamagedHelmet|$shared/DamagedHelmet/glTF/DamagedHelmet.gltf"
  "Duck|$shared/Duck/glTF/Duck.gltf"
  "CesiumMilkTruck|$shared/CesiumMilkTruck/glTF/CesiumMilkTruck.gltf"
  "FZKHaus|$shared/FZKHaus/FZKHaus.glb"
  "SimpleDolly|$shared/SimpleDolly/glTF/simple-dolly.gltf"
  "RetroUFO|$shared/RetroUFO/retroufo.glb"
  "LowPoly|$shared/LowPoly/glTF/low-poly.gltf"
)
rows=()
for entry in "${scenes[@]}"; do
  IFS='|' read -r name file <<<"$entry"
  out="$tmp/$name"
  "$build/bin/obscura" render "$file" --size "$size" --buffers albedo,N --out "$out" --quiet
  oiiotool "$out/beauty.png" "$out/albedo.png" "$out/N.png" --mosaic 3x1 -o "$tmp/$name.row.png"
  rows+=("$tmp/$name.row.png")
done
mkdir -p docs/images
oiiotool "${rows[@]}" --mosaic "1x${#rows[@]}" -o docs/images/contact_sheet.png
echo "contact_sheet: docs/images/contact_sheet.png (${#rows[@]} scenes, beauty | albedo | N at $size each)"
