#!/bin/sh
# make demo: bake the embedded default scene, then render a handful of its frames.
set -eu
BUILD=${1:-build}
BIN=$BUILD/anim-bake
OUT=$BUILD/demo
mkdir -p "$OUT"
export MESA_SHADER_CACHE_DIR="$PWD/$BUILD/mesa-cache"
"$BIN" bake -o "$OUT/walk.bvh" --report "$OUT/walk.jsonl"
"$BIN" info "$OUT/walk.bvh" | head -n 4
"$BIN" render "$OUT/walk.bvh" --frames 0:1200:150 --size 480x320 --camera follow \
  --scene config/default/scene.xml --png "$OUT/frame_%04d.png"
echo "demo: the baked walk is $OUT/walk.bvh (report: $OUT/walk.jsonl)"
echo "demo: rendered frames: $(ls "$OUT"/frame_*.png | tr '\n' ' ')"
