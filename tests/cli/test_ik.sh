#!/bin/sh
# anim-bake ik: effectors by alias and joint name moved to their targets
# (checked with `anim-bake positions` on the output), two and four
# effectors, per-frame targets from a CSV on a multi-frame clip, joint
# limits from the character folder and --limits, poles, the stats file,
# --plain following a moving target without jumps,
# unreachable targets, the untouched 0-iteration case, usage errors (exit 2)
# and located input errors (exit 1) that write nothing.
. tests/cli/lib.sh

PROT=$(need_shared thesis/animations/protagonist/bones.cfg)
CMU=$(need_shared cmu/01_01_first240.bvh)
PY=python3; [ -x /usr/bin/python3 ] && PY=/usr/bin/python3
CHECK="$AB_ROOT/tests/cli/ik_check.py"
chk() { $PY "$CHECK" "$@"; }

# ---- usage errors: exit 2 and no output file -------------------------------
printf 'HIERARCHY\nROOT r\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Xrotation Yrotation Zrotation\n\tJOINT a\n\t{\n\t\tOFFSET 0 1 0\n\t\tCHANNELS 3 Xrotation Yrotation Zrotation\n\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 1 0\n\t\t}\n\t}\n}\nMOTION\nFrames: 1\nFrame Time: 0.5\n0 0 0 0 0 0\n' > "$T/arm.bvh"
expect_exit 0 "--help exits 0" ab ik --help
case "$OUT" in *usage:*--effector*--targets*--limits*--pole*--stats*) _ok "--help lists the options" ;;
  *) _notok "--help lists the options" "$OUT" ;; esac
usage_case() { # NAME ARGS...: exit 2, no output written
  name=$1; shift
  rm -f "$T/u.bvh"
  expect_exit 2 "usage: $name" ab ik "$@" -o "$T/u.bvh"
  check "usage: $name writes nothing" test ! -e "$T/u.bvh"
}
usage_case "unknown option" "$T/arm.bvh" --effector a=0,2,0 --bogus
usage_case "no input" --effector a=0,2,0
usage_case "two inputs" "$T/arm.bvh" "$T/arm.bvh" --effector a=0,2,0
usage_case "no effector" "$T/arm.bvh"
for spec in "a=1,2" "a=1,2,3,4" "=1,2,3" "a=1,x,3" "a=1,2,3,w=-1" "a=1,2,3,w=x" "a=1,2,3,chain=-1" \
            "a=1,2,3,chain=1.5" "a=1,2,3,foo=1" "a=1,2,3,q=0,0,1" "a=1,2,3,q=0,0,0,0" "a=1,2,3,w=1,w=2" \
            "a,1,2,3" "a=" "a=1,,3"; do
  usage_case "malformed --effector '$spec'" "$T/arm.bvh" --effector "$spec"
done
for spec in "a" "a=1,2" "a=1,2,3,w=1"; do
  usage_case "malformed --pole '$spec'" "$T/arm.bvh" --effector a=0,2,0 --pole "$spec"
done
for v in 0 -1 x 1.5 100001; do
  usage_case "--iterations $v" "$T/arm.bvh" --effector a=0,2,0 --iterations "$v"
done
for v in 0 -1 x nan; do
  usage_case "--tolerance $v" "$T/arm.bvh" --effector a=0,2,0 --tolerance "$v"
done
for v in "" x 1:2:0 "0:2,3" "::-1"; do
  usage_case "--frames '$v'" "$T/arm.bvh" --effector a=0,2,0 --frames "$v"
done
usage_case "--limits without --config" "$T/arm.bvh" --effector a=0,2,0 --limits "$T/l.cfg"
expect_exit 2 "usage: --effector without a value" ab ik "$T/arm.bvh" --effector
case "$ERR" in *"option '--effector' needs a value"*) _ok "a missing value is named" ;; *) _notok "a missing value is named" "$ERR" ;; esac

# ---- the hand-made arm: exact answers ----------------------------------------
# Joint a sits at (0,1,0) with a bone of length 1 up to a.End; pulling the End
# Site to (1,1,0) must turn a by -90 degrees about Z.
ok_if "an End Site effector by joint name" ab ik "$T/arm.bvh" --effector a.End=1,1,0,chain=1 -o "$T/arm_out.bvh" -q
run ab positions "$T/arm_out.bvh" --frames 0 -o "$T/arm_pos.json"
check "a.End reaches (1,1,0)" chk near "$T/arm_pos.json" 0 a.End 1 1 0 1e-3
check "the root did not move" chk near "$T/arm_pos.json" 0 a 0 1 0 1e-9
check "joint a turned -90 degrees about Z" chk hinge "$T/arm_out.bvh" a 0 0 1 -90 -90 1e-3
ok_if "standard input to standard output" sh -c "'$AB_BIN' ik - --effector a.End=1,1,0,chain=1 -q < '$T/arm.bvh' > '$T/arm_stdout.bvh'"
check "standard output holds the same BVH" cmp -s "$T/arm_out.bvh" "$T/arm_stdout.bvh"

# A target already reached: 0 iterations and the motion values unchanged.
ok_if "a target already reached" ab ik "$T/arm.bvh" --effector a.End=0,2,0 --stats "$T/arm_stats.json" -o "$T/arm_same.bvh" -q
check "no iteration for a reached target" chk stats "$T/arm_stats.json" 1 1
check "0 iterations" grep -q '"iterations":0' "$T/arm_stats.json"
check "the pose is untouched" chk motion_same "$T/arm.bvh" "$T/arm_same.bvh" 0

# Unreachable: stretched toward the target, reported, exit 0.
rm -f "$T/far.bvh"
expect_exit 0 "an unreachable target still exits 0" ab ik "$T/arm.bvh" --effector a.End=0,0,100,chain=1 --stats "$T/far.json" -o "$T/far.bvh"
case "$ERR" in *"warning: effector a.End did not reach its target on 1 of 1 frame"*) _ok "unreachable is warned about" ;;
  *) _notok "unreachable is warned about" "$ERR" ;; esac
check "unreachable: reached false in the stats" grep -q '"reached":false' "$T/far.json"
# chain=1: joint a stays at (0,1,0) and its bone of length 1 points at the target.
check "unreachable: the error is the distance left" $PY -c "import json,math,sys; s=json.load(open(sys.argv[1])); e=s['frames'][0]['effectors'][0]['error']; sys.exit(not abs(e - (math.hypot(1, 100) - 1)) < 1e-6)" "$T/far.json"
run ab positions "$T/far.bvh" --frames 0 -o "$T/far_pos.json"
check "unreachable: the bone points at the target" chk near "$T/far_pos.json" 0 a.End 0 0.990004950236 0.999950003750 1e-5
ok_if "-q silences the warning" ab ik "$T/arm.bvh" --effector a.End=0,0,100 -q -o "$T/far.bvh"
check "-q: nothing on stderr" test -z "$ERR"

# ---- bad input: exit 1, located, nothing written, old output kept ----------
printf 'keep\n' > "$T/keep.bvh"
bad_case() { # NAME ARGS...
  name=$1; shift
  expect_exit 1 "bad input: $name" ab ik "$@" -o "$T/keep.bvh"
  check "bad input: $name leaves the old output" grep -qx keep "$T/keep.bvh"
}
bad_case "missing input file" "$T/none.bvh" --effector a=0,2,0
bad_case "unknown joint" "$T/arm.bvh" --effector b=0,2,0
case "$ERR" in *"'b' is not a joint of"*) _ok "the unknown joint is named" ;; *) _notok "the unknown joint is named" "$ERR" ;; esac
bad_case "the root as effector" "$T/arm.bvh" --effector r=0,2,0
bad_case "nan target" "$T/arm.bvh" --effector a.End=nan,2,0
bad_case "inf target" "$T/arm.bvh" --effector a.End=1,inf,0
bad_case "two effectors on one joint" "$T/arm.bvh" --effector a.End=0,2,0 --effector a.End=1,1,0
bad_case "a pole on a joint that is no knee" "$T/arm.bvh" --effector a.End=1,1,0 --pole a.End=0,0,1
bad_case "--frames outside the clip" "$T/arm.bvh" --effector a.End=1,1,0 --frames 3:5
bad_case "missing config folder" "$T/arm.bvh" --config "$T/nodir" --effector a.End=1,1,0
csv_case() { # NAME LOCATION CSV-TEXT
  printf "$3" > "$T/t.csv"
  bad_case "CSV $1" "$T/arm.bvh" --targets "$T/t.csv"
  expect_diag "CSV $1 at $2" "$T/t.csv:$2"
}
csv_case "bad header" 1:18 'frame,effector,x,why,z\n0,a.End,1,1,0\n'
csv_case "short header" 1:1 'frame,effector,x\n'
csv_case "no header" 1:1 ''
csv_case "too few fields" 2:12 'frame,effector,x,y,z\n0,a.End,1,1\n'
csv_case "too many fields" 2:15 'frame,effector,x,y,z\n0,a.End,1,1,0,9\n'
csv_case "bad frame" 3:1 'frame,effector,x,y,z\n0,a.End,1,1,0\n0x1,a.End,1,1,0\n'
csv_case "negative frame" 2:1 'frame,effector,x,y,z\n-1,a.End,1,1,0\n'
csv_case "frame past the clip" 2:1 'frame,effector,x,y,z\n1,a.End,1,1,0\n'
csv_case "unknown effector" 2:3 'frame,effector,x,y,z\n0,b,1,1,0\n'
csv_case "bad number" 2:11 'frame,effector,x,y,z\n0,a.End,1,one,0\n'
csv_case "nan" 2:13 'frame,effector,x,y,z\n0,a.End,1,1,nan\n'
csv_case "missing number" 2:11 'frame,effector,x,y,z\n0,a.End,1,,0\n'
csv_case "duplicate row" 3:4 'frame,effector,x,y,z\n0,a.End,1,1,0\n0, a.End,1,1,0\n'
csv_case "incomplete orientation" 2:19 'frame,effector,x,y,z,qx,qy,qz,qw\n0,a.End,1,1,0,0,0,,1\n'
csv_case "zero orientation" 2:15 'frame,effector,x,y,z,qx,qy,qz,qw\n0,a.End,1,1,0,0,0,0,0\n'
csv_case "CRLF and comments keep the line count" 5:9 '# targets\r\n\r\nframe,effector,x,y,z\r\n0,a.End,1,1,0\r\n0,a.End,x,1,0\r\n'
csv_case "lone CRs end lines too" 4:9 '# targets\rframe,effector,x,y,z\r0,a.End,1,1,0\r0,a.End,x,1,0\r'

# A CSV that is fine: comments, blank lines, spaces, CRLF, an orientation.
printf '# frame 0\r\nframe, effector, x, y, z, qx, qy, qz, qw\r\n\r\n0, a.End, 1, 1, 0, , , ,\r\n' > "$T/ok.csv"
ok_if "a CSV with comments, blanks and CRLF" ab ik "$T/arm.bvh" --targets "$T/ok.csv" -q -o "$T/csv_out.bvh"
run ab positions "$T/csv_out.bvh" --frames 0 -o "$T/csv_pos.json"
check "the CSV target is reached" chk near "$T/csv_pos.json" 0 a.End 1 1 0 1e-3

if [ -z "$PROT" ] || [ -z "$CMU" ]; then
  skip_test "the reference character and the CMU clip" "no ../shared/testdata"
  echo "1..$_n"
  exit 0
fi
P=$(dirname "$PROT")
STAND=$P/keyframes/stand.bvh

# ---- one effector by alias on the reference character --------------------------
ok_if "L_HAND by alias" ab ik "$STAND" --config "$P" --effector L_HAND=12.5,-8,33 --stats "$T/s1.json" -o "$T/h1.bvh" -q
run ab positions "$T/h1.bvh" --frames 0 -o "$T/h1.json"
check "L_HAND moves the wrist (lHand) to the target" chk near "$T/h1.json" 0 lHand 12.5 -8 33 1.01e-3
check "stats: one frame, one effector" chk stats "$T/s1.json" 1 1
check "stats: no limits file (the protagonist has joints.cfg only)" grep -q '"limits":null' "$T/s1.json"
run ab positions "$STAND" --frames 0 -o "$T/stand.json"
ok_if "a chain of 2 bones" ab ik "$STAND" --config "$P" --effector L_HAND=12.5,-8,33,chain=2 -o "$T/h2.bvh" -q
run ab positions "$T/h2.bvh" --frames 0 -o "$T/h2.json"
check "chain=2: the wrist reaches" chk near "$T/h2.json" 0 lHand 12.5 -8 33 1.01e-3
check "chain=2: the shoulder and everything off the arm stay" chk same "$T/stand.json" "$T/h2.json" 1e-6 \
  hip abdomen chest neck head rCollar rShldr rForeArm rHand lCollar lShldr rThigh rShin rFoot lThigh lShin lFoot
ok_if "the same by joint name" ab ik "$STAND" --config "$P" --effector lHand=12.5,-8,33,chain=2 -o "$T/h3.bvh" -q
check "alias and joint name give the same file" cmp -s "$T/h2.bvh" "$T/h3.bvh"
bad_case "unknown alias" "$STAND" --config "$P" --effector L_HND=1,2,3
case "$ERR" in *"'L_HND' is neither an alias in"*bones.cfg*) _ok "the unknown alias is named" ;; *) _notok "the unknown alias is named" "$ERR" ;; esac
bad_case "an alias without --config" "$STAND" --effector L_HAND=1,2,3

# ---- two and four effectors ------------------------------------------------------
ok_if "both hands" ab ik "$STAND" --config "$P" --effector L_HAND=12,-8,33 --effector R_HAND=-12,-8,33 --stats "$T/s2.json" -o "$T/m2.bvh" -q
run ab positions "$T/m2.bvh" --frames 0 -o "$T/m2.json"
check "both hands: left reached" chk near "$T/m2.json" 0 lHand 12 -8 33 1.01e-3
check "both hands: right reached" chk near "$T/m2.json" 0 rHand -12 -8 33 1.01e-3
check "both hands: stats" chk stats "$T/s2.json" 1 2
ok_if "hands and feet (feet held where they are)" ab ik "$STAND" --config "$P" --effector L_HAND=13,-6,36 --effector R_HAND=-13,-6,36,w=0.5 \
  --effector L_FOOT --effector R_FOOT --stats "$T/s4.json" -o "$T/m4.bvh" -q
run ab positions "$T/m4.bvh" --frames 0 -o "$T/m4.json"
check "four effectors: left hand" chk near "$T/m4.json" 0 lHand 13 -6 36 1.01e-3
check "four effectors: right hand" chk near "$T/m4.json" 0 rHand -13 -6 36 1.01e-3
check "four effectors: the feet stay" chk same "$T/stand.json" "$T/m4.json" 1.01e-3 lFoot rFoot
check "four effectors: stats" chk stats "$T/s4.json" 1 4
check "four effectors: every target reached" grep -q '"frames_reached":1' "$T/s4.json"

# ---- an accelerated step that overshoots must not end the solve -------------------
# These 2-bone targets are reachable; the solver's fourth, accelerated step
# straightens the knee past them, and plain FABRIK going on from there gained
# nothing, which used to end the solve 0.9 (CMU), 0.21 and 0.55 (reference
# character) away. It now goes on from the best iterate.
ok_if "a 2-bone leg past an overshoot (CMU frame 140)" ab ik "$CMU" --frames 140:141 \
  --effector LeftFoot=12.008019903341381,2.4654422143939456,-15.125063177639486,chain=2 --stats "$T/over1.json" -o "$T/over1.bvh" -q
check "... reaches its target" grep -q '"frames_reached":1' "$T/over1.json"
ok_if "a 2-bone leg past an overshoot (walk_left)" ab ik "$P/keyframes/walk_left.bvh" --config "$P" \
  --effector L_FOOT=4.156153218364733,0.33501507425665955,-29.751224271321544,chain=2 --stats "$T/over2.json" -o "$T/over2.bvh" -q
check "... reaches its target" grep -q '"frames_reached":1' "$T/over2.json"
ok_if "a 2-bone arm past an overshoot (crouch)" ab ik "$P/keyframes/crouch.bvh" --config "$P" \
  --effector R_HAND=-16.076341601348027,-19.924920369435092,17.952014498142805,chain=2 --stats "$T/over3.json" -o "$T/over3.bvh" -q
check "... reaches its target" grep -q '"frames_reached":1' "$T/over3.json"
run ab positions "$T/over3.bvh" --frames 0 -o "$T/over3.json.pos"
check "... and the written wrist is there" chk near "$T/over3.json.pos" 0 rHand -16.076341601348027 -19.924920369435092 17.952014498142805 1.01e-3

# ---- joints with fewer than three rotation channels ------------------------------
# stand.bvh made over: rForeArm without channels, lForeArm with Zrotation only.
# The solver turns them only as the written file can say, so what the stats
# report is what the file holds.
$PY - "$STAND" "$T/fewch.bvh" <<'PY'
import sys
out, values, chans, keep, name = [], [], [], [], None
lines = open(sys.argv[1]).read().split("\n")
k = 0
while not lines[k].startswith("MOTION"):
    w = lines[k].split()
    if w and w[0] in ("ROOT", "JOINT"):
        name = w[1]
    if w and w[0] == "CHANNELS":
        n = int(w[1])
        if name == "rForeArm":
            new = []
        elif name == "lForeArm":
            new = ["Zrotation"]
        else:
            new = w[2:]
        keep += [len(chans) + w[2:].index(c) for c in new]
        chans += w[2:]
        lines[k] = lines[k][: len(lines[k]) - len(lines[k].lstrip())] + " ".join(["CHANNELS", str(len(new))] + new)
    out.append(lines[k])
    k += 1
out += lines[k : k + 3]
for l in lines[k + 3 :]:
    if l.strip():
        v = l.split()
        out.append(" ".join(v[i] for i in keep))
open(sys.argv[2], "w").write("\n".join(out) + "\n")
PY
ok_if "a joint without rotation channels on the chain" ab ik "$T/fewch.bvh" \
  --effector rHand=-13.088422913481288,2.981379682172924,27.188706063091338,chain=3 --stats "$T/few0.json" -o "$T/few0.bvh" -q
ok_if "a joint with one rotation channel on the chain" ab ik "$T/fewch.bvh" \
  --effector lHand=13.088422913481288,2.981379682172924,27.188706063091338,chain=3 --stats "$T/few1.json" -o "$T/few1.bvh" -q
for k in 0 1; do
  run ab positions "$T/few$k.bvh" --frames 0 -o "$T/few$k.pos.json"
  check "few channels ($k): the stats' error is the written file's" $PY -c "
import json, math, sys
st = json.load(open(sys.argv[1]))['frames'][0]['effectors'][0]
p = json.load(open(sys.argv[2]))['frames']['0'][st['name']]
d = math.dist(p, st['target'])
assert abs(d - st['error']) <= 1e-6, (d, st['error'])
" "$T/few$k.json" "$T/few$k.pos.json"
done
check "few channels: the one-channel forearm turns about Z only" chk hinge "$T/few1.bvh" lForeArm 0 0 1 -180 180 1e-4
check "few channels: and the left hand still reaches" grep -q '"frames_reached":1' "$T/few1.json"
# A joint with two rotation channels turns about its first; its second keeps
# each frame's value (it was written as 0).
cat > "$T/two.bvh" <<'EOF'
HIERARCHY
ROOT Hips
{
	OFFSET 0 0 0
	CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
	JOINT Chest
	{
		OFFSET 0 10 0
		CHANNELS 2 Zrotation Xrotation
		JOINT Neck
		{
			OFFSET 0 5 0
			CHANNELS 3 Zrotation Yrotation Xrotation
			End Site
			{
				OFFSET 0 5 0
			}
		}
	}
}
MOTION
Frames: 2
Frame Time: 0.0333333
0 0 0 0 0 0 0 40 0 0 0
0 0 0 0 0 0 10 -30 0 0 0
EOF
ok_if "a joint with two rotation channels on the chain" ab ik "$T/two.bvh" \
  --effector Neck=-1,14.5,3,chain=1 --stats "$T/two.json" -o "$T/two_ik.bvh" -q
check "two channels: the second keeps each frame's value" $PY -c "
import sys
rows = open(sys.argv[1]).read().split('MOTION')[1].split(chr(10))[3:5]
x = [float(r.split()[7]) for r in rows]
assert abs(x[0] - 40) < 1e-6 and abs(x[1] + 30) < 1e-6, x
" "$T/two_ik.bvh"
check "two channels: the turn about the first brings the neck as near as any" $PY -c "
import json, math, sys
# Chest = Rz(z) Rx(x): the neck at (-sin z by, 10 + cos z by, bz)
for f, x in zip(json.load(open(sys.argv[1]))['frames'], (40, -30)):
    by, bz = 5 * math.cos(math.radians(x)), 5 * math.sin(math.radians(x))
    d = min(math.dist((-math.sin(z) * by, 10 + math.cos(z) * by, bz), (-1, 14.5, 3))
            for z in (k * 1e-3 for k in range(-3142, 3142)))
    assert f['max_error'] <= d + 1e-3, (f['max_error'], d)
" "$T/two.json"

# ---- per-frame targets on a multi-frame clip (joint names, no --config) ------
run ab positions "$CMU" --frames 0:40 -o "$T/cmu.json"
$PY - "$T/cmu.json" "$T/cmu.csv" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))["frames"]
with open(sys.argv[2], "w") as f:
    f.write("frame,effector,x,y,z\n")
    for k in range(0, 40, 2):
        p = d[str(k)]["LeftHand"]
        f.write("%d,LeftHand,%.6f,%.6f,%.6f\n" % (k, p[0], p[1] + 1.5, p[2] + 1.0))
        q = d[str(k)]["RightFoot"]
        f.write("%d,RightFoot,%.6f,%.6f,%.6f\n" % (k, q[0], q[1] + 0.5, q[2]))
    f.write("200,LeftHand,0,0,0\n")
PY
ok_if "CSV targets per frame" ab ik "$CMU" --targets "$T/cmu.csv" --effector LeftHand,chain=3 --effector RightFoot,chain=2 \
  --frames 10:30 --stats "$T/scmu.json" -o "$T/cmu_out.bvh" -q
check "--frames 10:30 writes 20 frames" grep -q '^Frames: 20$' "$T/cmu_out.bvh"
run ab positions "$T/cmu_out.bvh" --frames all -o "$T/cmu_out.json"
check "every CSV row in the slice is reached" chk csv "$T/cmu_out.json" "$T/cmu.csv" 1.01e-3 10
check "frames without a row hold the effectors in place" $PY -c "
import json, math, sys
a = json.load(open(sys.argv[1]))['frames']; b = json.load(open(sys.argv[2]))['frames']
for k in range(11, 30, 2):
    for j in ('LeftHand', 'RightFoot'):
        d = math.dist(a[str(k)][j], b[str(k - 10)][j])
        assert d <= 1.01e-3, (k, j, d)
" "$T/cmu.json" "$T/cmu_out.json"
check "joints off the chains are untouched" chk same "$T/cmu.json" "$T/cmu_out.json" 1e-6 --shift=10 \
  Hips Spine Spine1 Neck1 Head RightArm RightHand LeftUpLeg LeftFoot RightUpLeg LeftShoulder
check "CSV stats: 20 frames, 2 effectors" chk stats "$T/scmu.json" 20 2
ok_if "--effector targets with CSV overrides" ab ik "$CMU" --targets "$T/cmu.csv" --effector LeftHand=5,20,-12,chain=3 \
  --frames 0:6 -o "$T/cmu_def.bvh" -q
run ab positions "$T/cmu_def.bvh" --frames all -o "$T/cmu_def.json"
check "odd frames take the --effector target" chk near "$T/cmu_def.json" 3 LeftHand 5 20 -12 1.01e-3
check "even frames take the CSV row" chk csv "$T/cmu_def.json" "$T/cmu.csv" 1.01e-3 0
ok_if "a target orientation (q=)" ab ik "$CMU" --frames 0:1 --effector "LeftHand=18,25,-12,q=0,0,0.7071068,0.7071068" -o "$T/cmu_q.bvh" -q
run ab positions "$T/cmu_q.bvh" --frames 0 -o "$T/cmu_q.json"
check "q=: the wrist reaches" chk near "$T/cmu_q.json" 0 LeftHand 18 25 -12 1.01e-3
check "q=: the hand turns 90 degrees about Z in model space" chk orient "$T/cmu_q.bvh" LeftHand 0 0 1 1 1e-5
ok_if "a stepped slice" ab ik "$CMU" --effector LeftHand --frames 0:40:4 -o "$T/cmu_step.bvh" -q
# 0.0083333 is 120 fps rounded: four of its periods are 1/30 s (its product
# with 4, 0.0333332, said 30.0001 fps)
check "a stepped slice: 10 frames at 4 periods of the rate" sh -c "grep -q '^Frames: 10$' '$T/cmu_step.bvh' && grep -q '^Frame Time: 0.03333333333333333$' '$T/cmu_step.bvh'"

# ---- --plain: a redundant chain follows a moving target without jumps -----------
# The wrist target circles in front of the left shoulder (4 units round, 6
# units along -Z from it, within the arm's reach on every frame), each frame
# solved from its own input pose. Accelerated steps land the shoulder, arm and
# forearm on another of their solutions at frame 147 (the elbow moves 7.1
# units; the target moves at most 0.42 a frame); plain iterations keep every
# arm joint within twice the target's largest move per frame (0.42 at most).
run ab positions "$CMU" --frames 120:180 -o "$T/cmu_120.json"
$PY - "$T/cmu_120.json" "$T/circle.csv" <<'PY'
import json, math, sys
d = json.load(open(sys.argv[1]))["frames"]
with open(sys.argv[2], "w") as f:
    f.write("frame,effector,x,y,z\n")
    for k in range(120, 180):
        s, a = d[str(k)]["LeftShoulder"], 2 * math.pi * k / 120
        f.write("%d,LeftHand,%.6f,%.6f,%.6f\n" % (k, s[0] + 4 * math.cos(a), s[1] + 4 * math.sin(a),
                                                  s[2] - 6 + 2 * math.sin(2 * a)))
PY
ARM="LeftShoulder LeftArm LeftForeArm LeftHand LeftFingerBase LThumb"
for mode in accelerated plain; do
  flag=; [ $mode = plain ] && flag=--plain
  ok_if "$mode: a wrist target circling over 60 frames" ab ik "$CMU" --targets "$T/circle.csv" --effector LeftHand,chain=3 \
    --frames 120:180 $flag --stats "$T/circle_$mode.json" -o "$T/circle_$mode.bvh" -q
  check "$mode: every target reached" grep -q '"frames_reached":60' "$T/circle_$mode.json"
  check "$mode: the stats say plain or not" grep -q "\"plain\":$([ $mode = plain ] && echo true || echo false)" "$T/circle_$mode.json"
  run ab positions "$T/circle_$mode.bvh" --frames all -o "$T/circle_$mode.pos.json"
done
check "without --plain the elbow jumps (the case --plain is for)" \
  sh -c "! $PY '$CHECK' follow '$T/circle_accelerated.pos.json' '$T/circle.csv' 120 5 LeftForeArm"
check "with --plain no arm joint moves more than twice the target in a frame" \
  chk follow "$T/circle_plain.pos.json" "$T/circle.csv" 120 2 $ARM

# ---- joint limits ------------------------------------------------------------------
mkdir -p "$T/hero"
ln -s "$P/bones.cfg" "$P/actions.cfg" "$P/keyframes" "$T/hero/"
cat > "$T/hero/limits.cfg" <<'EOF'
<Limits>
	<Hinge alias="L_L_LEG" axis="1 0 0" min="0" max="150"/>
	<Ball alias="L_U_LEG" cone="40"/>
</Limits>
EOF
FOOT="L_FOOT=4.5,-8,12,chain=2"
ok_if "limits.cfg in the character folder" ab ik "$STAND" --config "$T/hero" --effector "$FOOT" --stats "$T/sl.json" -o "$T/lim.bvh" -q
check "stats name the limits file" grep -q "\"limits\":\"$T/hero/limits.cfg\"" "$T/sl.json"
check "the knee bends about its hinge axis within [0, 150]" chk hinge "$T/lim.bvh" lShin 1 0 0 0 150 1e-4
check "the thigh stays inside its 40 degree cone" chk cone "$T/lim.bvh" lThigh lShin 40 1e-3
check "a target the limits allow is reached within them" grep -q '"frames_reached":1' "$T/sl.json"
# 18 units above the hip joint, within the leg's length: a thigh within 40
# degrees of hanging down puts the knee 10 units below the hip at least, so
# the foot (13.7 units below the knee) stays under the hip's height + 3.7
ok_if "a target only the limits keep out of reach" ab ik "$STAND" --config "$T/hero" \
  --effector L_FOOT=3,0.5,46,chain=2 --stats "$T/sl_out.json" -o "$T/lim_out.bvh" -q
check "a target the limits keep out of reach is reported" grep -q '"reached":false' "$T/sl_out.json"
check "out of reach, the knee still bends about its hinge within [0, 150]" chk hinge "$T/lim_out.bvh" lShin 1 0 0 0 150 1e-4
check "out of reach, the thigh stays inside its 40 degree cone" chk cone "$T/lim_out.bvh" lThigh lShin 40 1e-3
# a target where the hand already is, the shoulder 74 degrees off rest and its
# cone 30: solved into the cone, not written unchanged
mkdir -p "$T/arm30"
ln -s "$P/bones.cfg" "$T/arm30/"
printf '<Limits>\n\t<Ball alias="L_U_ARM" cone="30"/>\n</Limits>\n' > "$T/arm30/limits.cfg"
run ab positions "$STAND" --frames 0 -o "$T/stand.pos.json"
HAND=$($PY -c 'import json,sys; print(",".join("%.9g" % v for v in json.load(open(sys.argv[1]))["frames"]["0"]["lHand"]))' "$T/stand.pos.json")
ok_if "a target on the hand, the shoulder outside its cone" ab ik "$STAND" --config "$T/arm30" \
  --effector "L_HAND=$HAND,chain=2" --stats "$T/arm30.json" -o "$T/arm30.bvh" -q
check "the input outside its limits is solved, though on its target" sh -c "! grep -q '\"iterations\":0' '$T/arm30.json'"
check "the shoulder ends inside its 30 degree cone" chk cone "$T/arm30.bvh" lShldr lForeArm 30 1e-3
ok_if "--no-limits" ab ik "$STAND" --config "$T/hero" --no-limits --effector "$FOOT" -o "$T/nolim.bvh" -q
run ab positions "$T/nolim.bvh" --frames 0 -o "$T/nolim.json"
check "without limits the foot reaches" chk near "$T/nolim.json" 0 lFoot 4.5 -8 12 1.01e-3
check "the limits change the result" sh -c "! cmp -s '$T/lim.bvh' '$T/nolim.bvh'"
# an orientation the limits forbid is reported, not hidden
cat > "$T/footlim.cfg" <<'EOF'
<Limits>
	<Hinge alias="L_FOOT" axis="1 0 0" min="0" max="10"/>
</Limits>
EOF
run ab ik "$STAND" --config "$P" --limits "$T/footlim.cfg" --effector "L_FOOT,q=0,0.6428,0,0.766" --stats "$T/so.json" -o "$T/so.bvh"
check "an orientation the hinge forbids: still exit 0" test "$RC" -eq 0
case "$ERR" in *"effector L_FOOT missed its orientation on 1 of 1 frame, by up to"*) _ok "... with a warning" ;; *) _notok "... with a warning" "$ERR" ;; esac
check "... and its miss in the stats" $PY -c "
import json, sys
e = json.load(open(sys.argv[1]))['frames'][0]['effectors'][0]
assert e['orient_error_deg'] > 10, e
" "$T/so.json"
run ab ik "$STAND" --config "$P" --no-limits --effector "L_FOOT,q=0,0.6428,0,0.766" --stats "$T/so2.json" -o "$T/so2.bvh"
case "$ERR" in *"missed its orientation"*) _notok "without the limit the orientation is taken" "$ERR" ;; *) _ok "without the limit the orientation is taken" ;; esac
check "... to within 1e-4 degrees" $PY -c "
import json, sys
e = json.load(open(sys.argv[1]))['frames'][0]['effectors'][0]
assert e['orient_error_deg'] < 1e-4, e
" "$T/so2.json"

# ik reads only the aliases and limits of the folder: bones.cfg and
# limits.cfg alone will do, and an actions.cfg it does not use cannot fail it
mkdir -p "$T/slim"
ln -s "$P/bones.cfg" "$T/hero/limits.cfg" "$T/slim/"
ok_if "a folder of bones.cfg and limits.cfg alone" ab ik "$STAND" --config "$T/slim" --effector "$FOOT" -o "$T/slim.bvh" -q
check "... solves as the whole character folder does" cmp -s "$T/lim.bvh" "$T/slim.bvh"
printf '<Actions><Oops' > "$T/slim/actions.cfg"
ok_if "a broken actions.cfg beside them" ab ik "$STAND" --config "$T/slim" --effector "$FOOT" -o "$T/slim2.bvh" -q
check "... changes nothing" cmp -s "$T/lim.bvh" "$T/slim2.bvh"
cat > "$T/knee.cfg" <<'EOF'
<Limits>
	<Hinge alias="L_L_LEG" axis="1 0 0" min="0" max="60"/>
</Limits>
EOF
ok_if "--limits FILE" ab ik "$STAND" --config "$P" --limits "$T/knee.cfg" --effector "L_FOOT=4.8,2,5,chain=2" -o "$T/knee.bvh" -q
check "--limits: the knee within [0, 60]" chk hinge "$T/knee.bvh" lShin 1 0 0 0 60 1e-4
cat > "$T/badlim.cfg" <<'EOF'
<Limits>
	<Hinge alias="L_L_LEG" axis="1 0 0" min="0" max="150"/>
	<Ball alias="L_LEG" cone="40"/>
	<Ball alias="L_U_LEG" cone="x"/>
</Limits>
EOF
bad_case "limits.cfg errors" "$STAND" --config "$P" --limits "$T/badlim.cfg" --effector "$FOOT"
expect_diag "an unknown alias in limits.cfg is located" "$T/badlim.cfg:3:8"
expect_diag "every limits.cfg error is reported" "$T/badlim.cfg:4:24"
cp "$T/badlim.cfg" "$T/hero/limits.cfg"
bad_case "a bad limits.cfg in the folder" "$STAND" --config "$T/hero" --effector "$FOOT"
expect_diag "the folder's limits.cfg is located" "$T/hero/limits.cfg:3:8"
ok_if "--no-limits skips a bad limits.cfg" ab ik "$STAND" --config "$T/hero" --no-limits --effector "$FOOT" -o "$T/nolim2.bvh" -q
bad_case "a missing --limits file" "$STAND" --config "$P" --limits "$T/none.cfg" --effector "$FOOT"

# ---- poles choose the bend plane ---------------------------------------------------
for side in front:-30 back:30; do
  pn=${side%%:*}; py=${side#*:}
  ok_if "a pole $pn of the knee" ab ik "$STAND" --config "$P" --effector L_FOOT=4.5,-2,8,chain=2 --pole "L_L_LEG=4.8,$py,15" -o "$T/pole_$pn.bvh" -q
  run ab positions "$T/pole_$pn.bvh" --frames 0 -o "$T/pole_$pn.json"
  check "pole $pn: the foot reaches" chk near "$T/pole_$pn.json" 0 lFoot 4.5 -2 8 1.01e-3
  check "pole $pn: the knee bends toward the pole" chk side "$T/pole_$pn.json" lThigh lShin lFoot 4.8 "$py" 15 1
done
check "the two poles bend the knee apart" sh -c "! cmp -s '$T/pole_front.bvh' '$T/pole_back.bvh'"
check "pole front: the knee is not on the back side" sh -c "! $PY '$CHECK' side '$T/pole_front.json' lThigh lShin lFoot 4.8 30 15 1 > /dev/null"

# ---- limited solves that a first pass sends the wrong way ---------------------------
# The default character's limits, its feet held, a hand reaching down and
# forward: the first limited pass ends farther off than the stand pose,
# which counted as no progress, and the frame was written as the input,
# 0.42-0.46 off (a reach animated down 1 cm a frame popped back upright).
DEF=$AB_ROOT/config/default
maxerr() { $PY -c 'import json, sys; print(json.load(open(sys.argv[1]))["summary"]["max_error"])' "$1"; }
for y in 0.66 0.60; do
  ok_if "a low reach with the feet held (y $y)" ab ik "$DEF/keyframes/stand.bvh" -q --config "$DEF" \
    --effector L_FOOT --effector R_FOOT --effector "L_HAND=0.2,$y,0.35" --stats "$T/low.json" -o "$T/low.bvh"
  check "... comes within 0.005 of every target" $PY -c 'import sys; sys.exit(not float(sys.argv[1]) < 0.005)' "$(maxerr "$T/low.json")"
done
# A pole where the shoulder's twist limit does not let the elbow go: the
# limb turns about the line to its target as far round toward the pole as
# the limit allows (the hand was left 0.17 off), and a knee pole behind
# the leg no longer keeps the foot 0.23 from its target.
for c in "L_HAND=0.35,1.25,0.25,chain=2 --pole L_L_ARM=0.3,1.1,0.6" "L_FOOT=0.12,0.25,0.1,chain=2 --pole L_L_LEG=0.09,0.5,-0.6"; do
  # shellcheck disable=SC2086
  ok_if "a pole the limits forbid: $c" ab ik "$DEF/keyframes/stand.bvh" -q --config "$DEF" --effector $c \
    --stats "$T/fp.json" -o "$T/fp.bvh"
  check "... the target is reached" $PY -c 'import sys; sys.exit(not float(sys.argv[1]) <= 1e-3)' "$(maxerr "$T/fp.json")"
done

# ---- weights, orientations and ranges on the command line ----------------------------
# w=0 pulls least: two hands pulling the chest apart, the one of weight 0
# leaves it where the other alone puts it (w=0 counted as w=1).
ok_if "w=0 bakes" ab ik "$STAND" -q --config "$P" --effector L_HAND=60,-10,40,w=1 --effector R_HAND=-60,-10,40,w=0 -o "$T/w0.bvh"
ok_if "... as the left hand alone" ab ik "$STAND" -q --config "$P" --effector L_HAND=60,-10,40 -o "$T/w0a.bvh"
run ab positions "$T/w0.bvh" --frames 0 -o "$T/w0.json"
run ab positions "$T/w0a.bvh" --frames 0 -o "$T/w0a.json"
check "... the chest where the left hand alone puts it" $PY -c '
import json, math, sys
a, b = (json.load(open(p))["frames"]["0"]["chest"] for p in sys.argv[1:])
sys.exit(not math.dist(a, b) < 0.05)' "$T/w0.json" "$T/w0a.json"
ok_if "w=0 on every effector pulls alike" ab ik "$STAND" -q --config "$P" --effector L_HAND=60,-10,40,w=0 --effector R_HAND=-60,-10,40,w=0 -o "$T/w00.bvh"
ok_if "... as w=1 on every one" ab ik "$STAND" -q --config "$P" --effector L_HAND=60,-10,40 --effector R_HAND=-60,-10,40 -o "$T/w11.bvh"
check "... the same pose" cmp -s "$T/w00.bvh" "$T/w11.bvh"
# A --targets row of positions alone keeps the --effector's q= (it was
# dropped, 118 degrees off, without a word).
printf 'frame,effector,x,y,z\n0,L_HAND,0.35,1.1,0.2\n' > "$T/pos_only.csv"
ok_if "a 5-column row with q= on the --effector" ab ik "$DEF/keyframes/stand.bvh" -q --config "$DEF" --no-limits \
  --targets "$T/pos_only.csv" --effector L_HAND,chain=3,q=0.3,0.2,0.1,0.9 -o "$T/q5.bvh"
check "... the hand takes q" chk orient "$T/q5.bvh" l_hand 0.3 0.2 0.1 0.9 1e-5
# q= of any length but zero: a tiny one is a direction like any other.
ok_if "q= of length 1e-20" ab ik "$DEF/keyframes/stand.bvh" -q --config "$DEF" --no-limits \
  --effector L_HAND=0.35,1.1,0.2,chain=3,q=3e-21,2e-21,1e-21,9e-21 -o "$T/qt.bvh"
check "... as the unit one" chk orient "$T/qt.bvh" l_hand 0.3 0.2 0.1 0.9 1e-5
# Targets past 1e150 would overflow the squared distances (the error was
# inf, the chain left as it was): refused, the CSV's located.
bad_case "an --effector target past 1e150" "$STAND" --config "$P" --effector L_HAND=1e155,0,0
printf 'frame,effector,x,y,z\n0,L_HAND,1,2e200,3\n' > "$T/far.csv"
bad_case "a CSV target past 1e150" "$STAND" --config "$P" --targets "$T/far.csv"
expect_diag "... located" "$T/far.csv:2:12"

# The stats and the summary are the written file's: at a scale of 1e6 the
# angles' 6 decimals put the hand 0.09 from a target the solve reached
# (reported as reached, 4e-6 off), and a warning says why.
ok_if "a skeleton a million times larger" ab convert "$CMU" --frames 0:1 --scale 1e6 -o "$T/big.bvh" -q
ab ik "$T/big.bvh" --effector LeftHand=14e6,20e6,-12e6 --stats "$T/big.json" -o "$T/bigo.bvh" 2> "$T/big.err"
run ab positions "$T/bigo.bvh" --frames 0 -o "$T/bigo.json"
check "... its stats give the written file's error" $PY -c '
import json, math, sys
s = json.load(open(sys.argv[1]))
p = json.load(open(sys.argv[2]))["frames"]["0"]["LeftHand"]
e = s["frames"][0]["effectors"][0]
sys.exit(not (abs(e["error"] - math.dist(p, [14e6, 20e6, -12e6])) < 1e-6 and not e["reached"]))' "$T/big.json" "$T/bigo.json"
check "... and a warning says the digits are short" grep -q "decimals put an effector" "$T/big.err"

# A frame number too large for any clip says so (it was "not a whole
# number"), and a CSV of a header alone is located at it.
printf 'frame,effector,x,y,z\n99999999999999999999,L_HAND,1,2,3\n' > "$T/hugeframe.csv"
bad_case "a frame number past every clip" "$STAND" --config "$P" --targets "$T/hugeframe.csv"
printf "%s\n" "$ERR" > "$T/hf.err"
expect_diag "... located" "$T/hugeframe.csv:2:1"
check "... and says it is too large" grep -q "is outside every clip" "$T/hf.err"
printf 'frame,effector,x,y,z\n' > "$T/header_only.csv"
bad_case "a CSV of its header alone" "$STAND" --config "$P" --targets "$T/header_only.csv"
expect_diag "... located at the header" "$T/header_only.csv:1:1"

# Five effectors whose plain steps trade one effector's error for another's:
# one plain step that gained nothing ended the solve at 14 iterations, 25
# tolerances off, whatever the cap; with a higher cap it now goes on.
printf '%s\n' frame,effector,x,y,z 0,L_HAND,5.643835118,9.322905589,39.763765530 \
  0,R_HAND,-5.347789460,-9.300753380,16.927044023 0,L_FOOT,3.362805032,13.294436992,4.486155489 \
  0,R_FOOT,-3.724139264,-14.937185496,6.441908153 0,HEAD,-9.474669296,-6.598825669,41.174208521 > "$T/five.csv"
ok_if "five effectors with a higher cap" ab ik "$STAND" -q --config "$P" --targets "$T/five.csv" --iterations 200 \
  --stats "$T/five.json" -o "$T/five.bvh"
check "... are reached" $PY -c 'import sys; sys.exit(not float(sys.argv[1]) <= 1e-3)' "$(maxerr "$T/five.json")"

echo "1..$_n"
