#!/bin/sh
# anim-bake positions: the crosscheck JSON shape, frame selections, agreement
# with Blender, three.js and Assimp on the CMU clip, stdin/stdout, errors.
. tests/cli/lib.sh

CMU=$(need_shared cmu/01_01_first240.bvh)
CMP=$AB_SHARED/tools/crosscheck/compare_positions.py
# The system interpreter starts fastest; any python3 will do.
PY=python3; [ -x /usr/bin/python3 ] && PY=/usr/bin/python3
have_py() { command -v "$PY" > /dev/null 2>&1; }

# A small clip authored here: 3 frames, two joints and an End Site.
cat > "$T/small.bvh" <<'BVH'
HIERARCHY
ROOT Hips
{
	OFFSET 1 2 3
	CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
	JOINT Arm
	{
		OFFSET 0 10 0
		CHANNELS 3 Zrotation Xrotation Yrotation
		End Site
		{
			OFFSET 5 0 0
		}
	}
}
MOTION
Frames: 3
Frame Time: 0.5
0 0 0 0 0 0 0 0 0
1 0 0 90 0 0 0 0 0
2 0 0 0 0 0 90 0 0
BVH

expect_exit 0 "--help exits 0" ab positions --help
case "$OUT" in *usage:*) _ok "--help prints usage" ;; *) _notok "--help prints usage" "$OUT" ;; esac
expect_exit 2 "unknown option is a usage error" ab positions --bogus "$T/small.bvh"
expect_exit 2 "no file is a usage error" ab positions
expect_exit 2 "two files are a usage error" ab positions "$T/small.bvh" "$T/small.bvh"
for sel in "" "x" "1:2:0" "1,,2" "mid:last:abc" " 1" "1 ,2" "0: 2"; do
  expect_exit 2 "malformed --frames '$sel' is a usage error" ab positions --frames "$sel" "$T/small.bvh"
done

# Hand-computed positions: frame 1 turns the root 90 degrees about Z.
run ab positions --frames all "$T/small.bvh"
if [ "$RC" -eq 0 ] && have_py; then
  printf '%s\n' "$OUT" > "$T/small.json"
  check "positions of the authored clip are the hand-computed ones" $PY - "$T/small.json" <<'PY'
import json, sys, math
d = json.load(open(sys.argv[1]))
want = {
  "0": {"Hips": [0, 0, 0], "Arm": [0, 10, 0], "Arm.End": [5, 10, 0]},
  "1": {"Hips": [1, 0, 0], "Arm": [-9, 0, 0], "Arm.End": [-9, 5, 0]},
  "2": {"Hips": [2, 0, 0], "Arm": [2, 10, 0], "Arm.End": [2, 15, 0]},
}
assert d["tool"] == "anim-bake" and d["file"] == "small.bvh"
assert d["joints"] == ["Hips", "Arm", "Arm.End"], d["joints"]
assert d["frames_loaded"] == 3 and d["frame_time"] == 0.5
assert list(d["frames"]) == ["0", "1", "2"]
for f, js in want.items():
    for j, p in js.items():
        q = d["frames"][f][j]
        assert math.dist(p, q) < 1e-12, (f, j, p, q)
PY
else
  _notok "positions of the authored clip" "exit $RC" "$ERR"
fi

run ab positions "$T/small.bvh"
if have_py; then
  printf '%s\n' "$OUT" > "$T/def.json"
  check "default frames are 0,1,mid,last without repeats" $PY -c '
import json, sys
d = json.load(open(sys.argv[1]))
assert list(d["frames"]) == ["0", "1", "2"], list(d["frames"])' "$T/def.json"
  ab positions --frames 2,0,2,-1 "$T/small.bvh" > "$T/dup.json"
  check "an explicit selection keeps its order and drops repeats" $PY -c '
import json, sys
assert list(json.load(open(sys.argv[1]))["frames"]) == ["2", "0"]' "$T/dup.json"
fi

expect_exit 1 "a frame outside the clip is an error" ab positions --frames 3 "$T/small.bvh" -o "$T/none.json"
check "no output file after the range error" test ! -e "$T/none.json"

ok_if "-o writes a file" ab positions --frames all "$T/small.bvh" -o "$T/o.json"
ab positions --frames all "$T/small.bvh" > "$T/stdout.json"
check "-o and standard output give the same bytes" cmp -s "$T/o.json" "$T/stdout.json"
ab positions --frames all - < "$T/small.bvh" > "$T/stdin.json"
# The file name differs ("-"); the frames must not.
check "reading standard input gives the same frames" sh -c \
  "sed 's/\"file\":\"[^\"]*\"//' '$T/stdin.json' > '$T/a'; sed 's/\"file\":\"[^\"]*\"//' '$T/o.json' > '$T/b'; cmp -s '$T/a' '$T/b'"

# Bad input: path:line:col, exit 1, no output, an existing output untouched.
printf 'HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Xrotation Yrotation Wrotation\n' > "$T/bad.bvh"
expect_exit 1 "a malformed BVH is exit 1" ab positions "$T/bad.bvh" -o "$T/bad.json"
expect_diag "the error names the bad channel's location" "$T/bad.bvh:5:33"
check "no output file after bad input" test ! -e "$T/bad.json"
echo keep > "$T/keep.json"
expect_exit 1 "bad input with an existing output" ab positions "$T/bad.bvh" -o "$T/keep.json"
check "the existing output is untouched" sh -c "[ \"\$(cat '$T/keep.json')\" = keep ]"
check "no temporary file is left behind" sh -c "! ls '$T' | grep -q tmp-"
printf 'HIERARCHY\nROOT A\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Xrotation Yrotation Zrotation\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n1 2 3\n4 5 x\n' > "$T/badnum.bvh"
expect_exit 1 "a bad number in MOTION is exit 1" ab positions "$T/badnum.bvh"
expect_diag "the error names the bad number" "$T/badnum.bvh:11:5"
expect_exit 1 "a missing file is exit 1" ab positions "$T/missing.bvh"

# The CMU clip against the three independent readers' dumps.
if [ -z "$CMU" ]; then
  skip_test "CMU positions vs Blender, three.js, Assimp" "no ../shared/testdata"
elif ! have_py; then
  skip_test "CMU positions vs Blender, three.js, Assimp" "no python3"
else
  ok_if "positions of every CMU frame" ab positions "$CMU" --frames all -o "$T/cmu.json"
  for tool in blender three assimp; do
    ok_if "CMU positions match $tool's within 1e-4" \
      $PY "$CMP" "$T/cmu.json" "${CMU%.bvh}.$tool.json" --tol 1e-4 --joints-only
  done
  check "the dump has 240 frames and End Sites named <parent>.End" $PY -c '
import json, sys
d = json.load(open(sys.argv[1]))
assert len(d["frames"]) == 240 and d["frames_loaded"] == 240
assert "Head.End" in d["joints"] and "Head.End" in d["frames"]["239"]' "$T/cmu.json"
fi
# OFFSETs and position channels, each finite, that add up past the largest
# number: an error naming the frame and joint, not null in the JSON, and no
# output; info's extent and diff (where NaN would compare as equal) alike.
# (not among testdata/bvh/*.bvh, which every round trip reads: its positions
# cannot be compared)
# A model file where a BVH is read: the error says what reads it.
PROT=$(need_shared thesis/models/protagonist.fbx)
if [ -n "$PROT" ]; then
  expect_exit 1 "positions of a model file is bad input" ab positions "$PROT"
  case "$ERR" in *"is a model file: 'anim-bake convert "*"--clip NAME"*) _ok "... with a hint to convert its clips" ;;
    *) _notok "... with a hint to convert its clips" "$ERR" ;; esac
fi
OVF=$AB_ROOT/testdata/bvh/overflow/positions.bvh
expect_exit 1 "positions past the largest number are an error" ab positions "$OVF" --frames all -o "$T/ovf.json"
check "... naming the frame and the joint" sh -c "printf '%s' \"\$1\" | grep -q \"positions.bvh: error: frame 1: the position of 'Spine'\"" _ "$ERR"
check "... and writing nothing" [ ! -e "$T/ovf.json" ]
expect_exit 1 "info's extent too" ab info "$OVF"
expect_exit 2 "diff cannot compare them (trouble)" ab diff "$OVF" "$OVF"
echo "1..$_n"
