#!/bin/sh
# anim-bake diff (BVH): exit status as cmp(1), worst joint and frame,
# unmatched joints, frame counts, --tol, --json, trouble.
. tests/cli/lib.sh

CMU=$(need_shared cmu/01_01_first240.bvh)
BLX=$(need_shared blender-exported/01_01_first240_blender_XYZ.bvh)
# The system interpreter starts fastest; any python3 will do.
PY=python3; [ -x /usr/bin/python3 ] && PY=/usr/bin/python3
have_py() { command -v "$PY" > /dev/null 2>&1; }

cat > "$T/a.bvh" <<'BVH'
HIERARCHY
ROOT Hips
{
	OFFSET 0 0 0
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
1 0 0 0 0 0 0 0 0
2 0 0 0 0 0 0 0 0
BVH
# The same motion in another order and with 6 channels on Arm.
sed 's/CHANNELS 3 Zrotation Xrotation Yrotation/CHANNELS 6 Xposition Yposition Zposition Xrotation Yrotation Zrotation/' "$T/a.bvh" |
  awk '/^MOTION/{m=1} m && /^[0-9]/ { print $1, $2, $3, $4, $5, $6, 0, 10, 0, $7, $8, $9; next } {print}' > "$T/a6.bvh"
# Arm turned 90 degrees about Z in frame 2: only Arm.End moves, by 5*sqrt(2).
awk '/^MOTION/{m=1} m && /^2 / { $7 = 90 } {print}' "$T/a.bvh" > "$T/turned.bvh"
# One frame less; a renamed joint.
head -n -1 "$T/a.bvh" > "$T/short.bvh"
sed -i 's/^Frames: 3/Frames: 2/' "$T/short.bvh"
sed 's/JOINT Arm/JOINT Arm2/' "$T/a.bvh" > "$T/renamed.bvh"

expect_exit 0 "--help exits 0" ab diff --help
case "$OUT" in *usage:*) _ok "--help prints usage" ;; *) _notok "--help prints usage" "$OUT" ;; esac
expect_exit 2 "unknown option is trouble (2)" ab diff --bogus "$T/a.bvh" "$T/a.bvh"
expect_exit 2 "one file is a usage error" ab diff "$T/a.bvh"
expect_exit 2 "three files are a usage error" ab diff "$T/a.bvh" "$T/a.bvh" "$T/a.bvh"
for v in -1 abc nan "" 0x10 0x1p6 inf; do expect_exit 2 "bad --tol '$v'" ab diff --tol "$v" "$T/a.bvh" "$T/a.bvh"; done
expect_exit 2 "both files on standard input is a usage error" ab diff - -

expect_exit 0 "a file equals itself" ab diff "$T/a.bvh" "$T/a.bvh"
expect_exit 0 "the same motion in other channels is equal" ab diff "$T/a.bvh" "$T/a6.bvh"
expect_exit 0 "--tol 0 on identical motion" ab diff --tol 0 "$T/a.bvh" "$T/a6.bvh"
expect_exit 1 "a turned joint differs" ab diff "$T/a.bvh" "$T/turned.bvh"
case "$OUT" in *"differ: max distance 7.0710678"*"joint 'Arm.End' frame 2"*) _ok "names the worst joint, frame and distance" ;;
  *) _notok "names the worst joint, frame and distance" "$OUT" ;; esac
expect_exit 0 "within a large tolerance it is equal" ab diff --tol 7.1 "$T/a.bvh" "$T/turned.bvh"
expect_exit 1 "just under the distance it differs" ab diff --tol 7.07 "$T/a.bvh" "$T/turned.bvh"
# The report prints the distance and the tolerance with digits enough to
# tell them apart: a root moved 0.5 against a tolerance of 0.4999999.
printf 'HIERARCHY\nROOT A\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Xposition Yposition Zposition\n\tEnd Site\n\t{\n\t\tOFFSET 0 1 0\n\t}\n}\nMOTION\nFrames: 1\nFrame Time: 0.5\n%s\n' "0 0 0" > "$T/h0.bvh"
sed 's/^0 0 0$/0.5 0 0/' "$T/h0.bvh" > "$T/h5.bvh"
expect_exit 1 "a distance of 0.5 differs at --tol 0.4999999" ab diff --tol 0.4999999 "$T/h0.bvh" "$T/h5.bvh"
check "... and the report says so without rounding the tolerance to 0.5" grep -q "max distance 0.5 at joint 'A' frame 0 (tolerance 0.4999999)" "$T/.out"
# Distances are not squared past the largest number: roots at +-1e200 are
# 2e200 apart, not infinitely.
sed 's/^0 0 0$/1e200 0 0/' "$T/h0.bvh" > "$T/hp.bvh"
sed 's/^0 0 0$/-1e200 0 0/' "$T/h0.bvh" > "$T/hm.bvh"
expect_exit 1 "roots 2e200 apart differ" ab diff "$T/hp.bvh" "$T/hm.bvh"
check "... by 2e200, not inf" grep -q "max distance 2e+200 at joint 'A'" "$T/.out"
expect_exit 1 "a different frame count differs" ab diff "$T/a.bvh" "$T/short.bvh"
case "$OUT" in *"frame counts differ"*"has 3"*"has 2"*) _ok "reports the frame counts" ;; *) _notok "reports the frame counts" "$OUT" ;; esac
expect_exit 1 "a joint missing in one file differs" ab diff "$T/a.bvh" "$T/renamed.bvh"
case "$OUT" in *"joint 'Arm' is only in"*"joint 'Arm2' is only in"*) _ok "names the unmatched joints" ;; *) _notok "names the unmatched joints" "$OUT" ;; esac
expect_exit 0 "standard input as one file" sh -c "'$AB_BIN' diff - '$T/a6.bvh' < '$T/a.bvh'"

expect_exit 2 "a missing file is trouble (2)" ab diff "$T/a.bvh" "$T/missing.bvh"
case "$ERR" in *"$T/missing.bvh"*error*) _ok "the missing file is named" ;; *) _notok "the missing file is named" "$ERR" ;; esac
printf 'HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Xrotation Yrotation Wrotation\n' > "$T/bad.bvh"
expect_exit 2 "a malformed file is trouble (2)" ab diff "$T/bad.bvh" "$T/a.bvh"
expect_diag "the error names the bad channel's location" "$T/bad.bvh:5:33"

if have_py; then
  run ab diff --json "$T/a.bvh" "$T/turned.bvh"
  printf '%s\n' "$OUT" > "$T/d.json"
  check "--json exits 1 for different files" test "$RC" -eq 1
  check "--json has the documented fields" "$PY" - "$T/d.json" <<'PY'
import json, sys, math
d = json.load(open(sys.argv[1]))
assert d["tool"] == "anim-bake" and d["differ"] is True and d["tol"] == 1e-4
assert d["frames"] == [3, 3] and d["frames_compared"] == 3 and d["joints_compared"] == 3
assert abs(d["max"] - 5 * math.sqrt(2)) < 1e-12
assert d["worst_joint"] == "Arm.End" and d["worst_frame"] == 2
assert d["only_in_a"] == [] and d["only_in_b"] == []
assert d["joints"]["Hips"] == 0 and d["joints"]["Arm"] == 0 and abs(d["joints"]["Arm.End"] - d["max"]) < 1e-15
PY
  run ab diff --json "$T/a.bvh" "$T/renamed.bvh"
  printf '%s\n' "$OUT" > "$T/r.json"
  check "--json lists unmatched joints" "$PY" -c '
import json, sys
d = json.load(open(sys.argv[1]))
assert d["differ"] and d["only_in_a"] == ["Arm", "Arm.End"] and d["only_in_b"] == ["Arm2", "Arm2.End"], d' "$T/r.json"
  run ab diff --json "$T/a.bvh" "$T/a.bvh"
  printf '%s\n' "$OUT" > "$T/s.json"
  check "--json for equal files" "$PY" -c '
import json, sys
d = json.load(open(sys.argv[1]))
assert d["differ"] is False and d["max"] == 0' "$T/s.json"
fi

if [ -n "$CMU" ] && [ -n "$BLX" ]; then
  # Blender's re-export of the CMU clip moves joints by up to about 4e-5.
  expect_exit 0 "Blender's XYZ re-export equals the CMU clip within 1e-4" ab diff "$CMU" "$BLX"
  expect_exit 1 "... but not within 1e-6" ab diff --tol 1e-6 "$CMU" "$BLX"
  # LeftToeBase is channels 19..21 of 96: turn it in frame 7 (line 188 + 7).
  awk 'NR == 195 { $20 = $20 + 10 } {print}' "$CMU" > "$T/cmu_p.bvh"
  expect_exit 1 "a perturbed CMU frame differs" ab diff "$CMU" "$T/cmu_p.bvh"
  case "$OUT" in *"joint 'LeftToeBase.End' frame 7"*) _ok "the perturbation is located" ;; *) _notok "the perturbation is located" "$OUT" ;; esac
else
  skip_test "diff on the CMU clip" "no ../shared/testdata"
fi
echo "1..$_n"
