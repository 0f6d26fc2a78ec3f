#!/bin/sh
# Cross-checks what `anim-bake convert` and `anim-bake bake` write with three
# independent BVH readers (Blender, three.js, Assimp; ../shared/tools/crosscheck).
#   make crosscheck            (BUILD selects the binary; default build/)
# For the CMU clip converted to every rotation order, to --fps 60 and to
# --fps 100 (copied frames among recomputed ones), it writes anim-bake's own
# positions of the output, runs cross_check.sh on the output with them, and
# checks anim-bake against each reader within 1e-4 units (and against the
# source clip's positions at coinciding frames). An authored file with
# partial position channels is converted and checked the same way against
# anim-bake's reading of the input.
# The first run installs Blender and three.js (setup.sh): several minutes.
# For each order it also records Blender's own baseline: Blender exports the
# source in that order and reads its export back ("blender-self", against
# anim-bake's positions of the source); that line is information only, it
# shows how far Blender's float32 import itself strays for the order.
# Results: $BUILD/crosscheck/summary.txt. Exit 0 when every pair agrees.
set -u
BUILD=${BUILD:-build}
BIN=$PWD/$BUILD/anim-bake
SHARED=${AB_SHARED:-$(cd .. && pwd)/shared}
CC_DIR=$SHARED/tools/crosscheck
SRC=$SHARED/testdata/cmu/01_01_first240.bvh
OUT=$PWD/$BUILD/crosscheck
TOL=1e-4
PY=python3; [ -x /usr/bin/python3 ] && PY=/usr/bin/python3

for f in "$BIN" "$SRC" "$CC_DIR/cross_check.sh" "$CC_DIR/compare_positions.py"; do
  [ -e "$f" ] || { echo "crosscheck: missing $f" >&2; exit 2; }
done
echo "crosscheck: setting up the readers (Blender, three.js, Assimp)..."
sh "$CC_DIR/setup.sh" > /dev/null || { echo "crosscheck: setup.sh failed" >&2; exit 2; }
rm -rf "$OUT"
mkdir -p "$OUT"
summary=$OUT/summary.txt
: > "$summary"
rc=0

# compare A.json B.json LABEL PAIR [info]: one summary line; fails above TOL
# unless the fifth argument says the line is information only
compare() {
  line=$("$PY" "$CC_DIR/compare_positions.py" "$1" "$2" --tol "$TOL" --joints-only --json)
  st=$?
  printf '%s\n' "$line" | "$PY" -c '
import json, sys
r = json.loads(sys.stdin.read())
print("%-14s %-22s max %.3g at frame %s joint %s (%d frames, %d points)%s" % (
    sys.argv[1], sys.argv[2], r["max_euclid_diff"], r["worst_frame"], r["worst_joint"],
    r["frames_compared"], r["points_compared"],
    "" if sys.argv[3] == "0" else "  above tol (information)" if sys.argv[4] == "info" else "  FAIL"))' \
    "$3" "$4" "$st" "${5:-}" | tee -a "$summary"
  [ "$st" -eq 0 ] || [ "${5:-}" = info ] || rc=1
}

# read_back BVH DIR MINE [info]: the three readers' positions of BVH into
# DIR (cross_check.sh, which compares them with MINE too; its log is
# DIR.log); its failure fails the run unless the line is information only
read_back() {
  sh "$CC_DIR/cross_check.sh" "$1" all "$2" "$3" > "$2.log" 2>&1 && return 0
  st=$?
  [ "${4:-}" = info ] && return 0
  echo "cross_check.sh exit $st on $1 (see $2.log)" | tee -a "$summary"
  rc=1
}

# readers_agree MINE DIR NAME LABEL: anim-bake's positions MINE against each
# reader's DIR/NAME.TOOL.json (written by read_back); a missing one fails
readers_agree() {
  for tool in blender three assimp; do
    j=$2/$3.$tool.json
    if [ -s "$j" ]; then compare "$1" "$j" "$4" "anim-bake:$tool"; else
      echo "$4: no $tool output" | tee -a "$summary"; rc=1; fi
  done
}

# blender_self ORDER DIR: Blender exports the source in ORDER and reads it back
blender_self() {
  bl="blender -b --factory-startup --python-exit-code 3 --python $CC_DIR/blender_bvh_positions.py --"
  $bl --in "$SRC" --frames 0 --export "$2/blender_$1.bvh" --export-rotate-mode "$1" > "$2/blender_self.log" 2>&1 &&
    $bl --in "$2/blender_$1.bvh" --frames all --out "$2/blender_self.json" >> "$2/blender_self.log" 2>&1 &&
    compare "$2/blender_self.json" "$OUT/source.json" "$1" "blender-self(info)" info
}

"$BIN" positions "$SRC" --frames all -o "$OUT/source.json" || exit 2
for v in XYZ XZY YXZ YZX ZXY ZYX fps60 fps100; do
  case $v in
    fps60) opts="--fps 60" ;;
    fps100) opts="--fps 100" ;;
    *) opts="--order $v" ;;
  esac
  f=$OUT/cmu_$v.bvh
  mine=$OUT/cmu_$v.mine.json
  # shellcheck disable=SC2086
  "$BIN" convert "$SRC" $opts -o "$f" || { echo "convert $opts failed" | tee -a "$summary"; rc=1; continue; }
  "$BIN" positions "$f" --frames all -o "$mine" || { rc=1; continue; }
  echo "== cmu_$v ($opts)" | tee -a "$summary"
  read_back "$f" "$OUT/$v" "$mine"
  readers_agree "$mine" "$OUT/$v" "cmu_$v" "$v"
  # The converted motion against the source, at the source's own times.
  # Output frame k is source frame k * 120 / rate where that is whole.
  if [ "$v" = fps60 ] || [ "$v" = fps100 ]; then
    "$PY" -c '
import json, sys
d, rate = json.load(open(sys.argv[1])), int(sys.argv[3])
d["frames"] = {str(int(k) * 120 // rate): v for k, v in d["frames"].items() if int(k) * 120 % rate == 0}
json.dump(d, open(sys.argv[2], "w"))' "$mine" "$OUT/$v.as-source.json" "${v#fps}"
    compare "$OUT/$v.as-source.json" "$OUT/source.json" "$v" "converted:source"
  else
    compare "$mine" "$OUT/source.json" "$v" "converted:source"
    blender_self "$v" "$OUT/$v" || echo "$v: Blender's own export failed (see $OUT/$v/blender_self.log)" | tee -a "$summary"
  fi
done
# Joints with one or two position channels (authored file): the readers
# disagree on the input (information only), and must agree on what convert
# writes with anim-bake's reading of the input.
PP=$PWD/testdata/bvh/partial_positions.bvh
pp_mine=$OUT/partial.mine.json
if "$BIN" positions "$PP" --frames all -o "$pp_mine" && "$BIN" convert "$PP" -o "$OUT/partial.bvh"; then
  echo "== partial position channels" | tee -a "$summary"
  read_back "$PP" "$OUT/partial_in" "$pp_mine" info
  for tool in blender three assimp; do
    j=$OUT/partial_in/partial_positions.$tool.json
    [ -s "$j" ] && compare "$pp_mine" "$j" input "anim-bake:$tool(info)" info
  done
  read_back "$OUT/partial.bvh" "$OUT/partial" "$pp_mine"
  readers_agree "$pp_mine" "$OUT/partial" partial converted
else
  echo "convert of $PP failed" | tee -a "$summary"; rc=1
fi
# What the bake writes (the default scene, every joint including the skirt)
# and what play writes (the reference character's queue), every frame.
bake_mine=$OUT/bake.mine.json
if "$BIN" bake -q -o "$OUT/bake.bvh" && "$BIN" positions "$OUT/bake.bvh" --frames all -o "$bake_mine"; then
  echo "== bake (default scene)" | tee -a "$summary"
  read_back "$OUT/bake.bvh" "$OUT/bake" "$bake_mine"
  readers_agree "$bake_mine" "$OUT/bake" bake bake
else
  echo "bake failed" | tee -a "$summary"; rc=1
fi

echo "summary: $summary"
[ "$rc" -eq 0 ] && echo "crosscheck: every pair agrees within $TOL" || echo "crosscheck: FAILED"
exit $rc
