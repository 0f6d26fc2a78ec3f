#!/bin/sh
# anim-bake convert: every rotation order, resampling, axes, scale, channel
# layouts, precision, trimming, lossless and deterministic round trips,
# standard input/output, usage errors and bad input.
. tests/cli/lib.sh

CMU=$(need_shared cmu/01_01_first240.bvh)
BLX=$(need_shared blender-exported/01_01_first240_blender_XYZ.bvh)
CMP=$AB_SHARED/tools/crosscheck/compare_positions.py
# The system interpreter starts fastest; any python3 will do.
PY=python3; [ -x /usr/bin/python3 ] && PY=/usr/bin/python3
have_py() { command -v "$PY" > /dev/null 2>&1; }

# Authored clip: two joints with their own orders, a joint with two rotation
# channels, 5 frames at 30 fps.
cat > "$T/small.bvh" <<'BVH'
HIERARCHY
ROOT Root
{
	OFFSET 0 0 0
	CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
	JOINT Mid
	{
		OFFSET 0 3 0
		CHANNELS 2 Xrotation Zrotation
		JOINT Tip
		{
			OFFSET 0 2 1
			CHANNELS 3 Yrotation Zrotation Xrotation
			End Site
			{
				OFFSET 1 0 0
			}
		}
	}
}
MOTION
Frames: 5
Frame Time: 0.033333
0 0 0 0 0 0 0 0 0 0 0
0.5 0.1 0 10 20 30 15 -40 100 10 -20
1 0.2 0 20 40 60 30 -80 170 20 -40
1.5 0.3 0 30 60 90 45 -120 -120 30 -60
2 0.4 0 40 80 120 60 -160 -50 40 -80
BVH

# positions_all IN OUT.json
positions_all() { ab positions --frames all "$1" -o "$2"; }
# same_positions A.json B.json: every joint of every frame within 1e-4
same_positions() { $PY "$CMP" "$1" "$2" --tol 1e-4 > /dev/null; }
same_positions_tol() { $PY "$CMP" "$1" "$2" --tol "$3" > /dev/null; }
# mapped A.json B.json NUM DEN TOL [scale] [axes]: frame k of B against frame
# k*NUM/DEN of A (where whole), A's positions mapped by scale and axes
mapped() {
  $PY - "$@" <<'PY'
import json, sys, math
a = json.load(open(sys.argv[1]))["frames"]; b = json.load(open(sys.argv[2]))["frames"]
num, den, tol = int(sys.argv[3]), int(sys.argv[4]), float(sys.argv[5])
s = float(sys.argv[6]) if len(sys.argv) > 6 else 1.0
ax = sys.argv[7] if len(sys.argv) > 7 else "keep"
def m(p):
    x, y, z = (c * s for c in p)
    return {"keep": [x, y, z], "z2y": [x, z, -y], "y2z": [x, -z, y]}[ax]
n, worst = 0, 0.0
for k, js in b.items():
    if int(k) * num % den:
        continue
    f = str(int(k) * num // den)
    for j, p in js.items():
        worst = max(worst, math.dist(m(a[f][j]), p)); n += 1
if n == 0 or worst > tol:
    print("compared %d, worst %g" % (n, worst)); sys.exit(1)
PY
}

expect_exit 0 "--help exits 0" ab convert --help
case "$OUT" in *usage:*) _ok "--help prints usage" ;; *) _notok "--help prints usage" "$OUT" ;; esac
case "$OUT" in *"convert MODEL --clip"*"--file-axes"*"--positions"*) _ok "--help shows the model form" ;;
  *) _notok "--help shows the model form" "$OUT" ;; esac

# Usage errors: exit 2 and nothing written.
S=$T/small.bvh O=$T/u.bvh
expect_exit 2 "unknown option" ab convert "$S" -o "$O" --bogus
case "$ERR" in *"unknown option '--bogus'"*) _ok "the unknown option is named" ;; *) _notok "the unknown option is named" "$ERR" ;; esac
expect_exit 2 "an option without its value" ab convert "$S" -o "$O" --fps
case "$ERR" in *"option '--fps' needs a value"*) _ok "the option missing its value is named" ;; *) _notok "the option missing its value is named" "$ERR" ;; esac
expect_exit 2 "a flag given a value" ab convert "$S" -o "$O" --quiet=1
expect_exit 2 "missing -o" ab convert "$S"
expect_exit 2 "missing input" ab convert -o "$O"
expect_exit 2 "two inputs" ab convert "$S" "$S" -o "$O"
for v in abc XYZW xy ""; do expect_exit 2 "bad --order '$v'" ab convert "$S" -o "$O" --order "$v"; done
for v in 0 -1 abc 1/0 29.97 0/1 60/ ""; do expect_exit 2 "bad --fps '$v'" ab convert "$S" -o "$O" --fps "$v"; done
for v in x 1,2 "::-1" "1:2:0" "0:3:x" ""; do expect_exit 2 "bad --frames '$v'" ab convert "$S" -o "$O" --frames "$v"; done
for v in 16 -1 x 2.5 ""; do expect_exit 2 "bad --precision '$v'" ab convert "$S" -o "$O" --precision "$v"; done
for v in 0 -2 abc inf; do expect_exit 2 "bad --scale '$v'" ab convert "$S" -o "$O" --scale "$v"; done
expect_exit 1 "a --scale that overflows the OFFSETs is exit 1" ab convert "$S" -o "$T/huge.bvh" --scale 1e308
case "$ERR" in "$S: error: "*) _ok "... and names the input" ;; *) _notok "... and names the input" "$ERR" ;; esac
check "... with no output" test ! -e "$T/huge.bvh"
expect_exit 2 "bad --axes" ab convert "$S" -o "$O" --axes x2y
expect_exit 2 "bad --channels" ab convert "$S" -o "$O" --channels some
check "no output after usage errors" test ! -e "$O"

# Bad input: path:line:col, exit 1, no output, an existing file untouched.
printf 'HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Xrotation Yrotation Wrotation\n' > "$T/bad.bvh"
expect_exit 1 "a malformed BVH is exit 1" ab convert "$T/bad.bvh" -o "$T/bad_out.bvh"
expect_diag "the error names the bad channel's location" "$T/bad.bvh:5:33"
check "no output file after bad input" test ! -e "$T/bad_out.bvh"
cp "$S" "$T/existing.bvh"
expect_exit 1 "bad input over an existing output" ab convert "$T/bad.bvh" -o "$T/existing.bvh"
check "the existing output is untouched" cmp -s "$S" "$T/existing.bvh"
check "no temporary file is left behind" sh -c "! ls '$T' | grep -q tmp-"
expect_exit 1 "a trim outside the clip is exit 1" ab convert "$S" --frames 7:9 -o "$T/trim_bad.bvh"
check "no output after the trim error" test ! -e "$T/trim_bad.bvh"
expect_exit 1 "a missing input is exit 1" ab convert "$T/missing.bvh" -o "$O"
mkdir -p "$T/adir"
expect_exit 1 "a folder as input is exit 1" ab convert "$T/adir" -o "$O"
check "... and is called a directory" sh -c "printf '%s' \"\$1\" | grep -q 'adir: error: cannot open: it is a directory'" _ "$ERR"
expect_exit 1 "a folder as output is exit 1" ab convert "$S" -o "$T/adir"
check "... called a directory before any work" sh -c "printf '%s' \"\$1\" | grep -q 'adir: error: cannot write output: it is a directory'" _ "$ERR"
check "... and left as it was" sh -c "test -d '$T/adir' && ! ls -A '$T' | grep -q tmp-"
# Writing through what is not a plain file: a link stays a link, a FIFO
# and a device are written in place, a dangling link fails as a write would.
ab convert "$S" -o "$T/plain.bvh"
printf 'old\n' > "$T/real.bvh"; ln -s real.bvh "$T/link.bvh"
ok_if "an output through a symbolic link" ab convert "$S" -o "$T/link.bvh"
check "... keeps the link" test -L "$T/link.bvh"
check "... and replaces the file it names" cmp -s "$T/real.bvh" "$T/plain.bvh"
mkfifo "$T/fifo"
( cat "$T/fifo" > "$T/from_fifo" ) &
ok_if "an output into a FIFO" ab convert "$S" -o "$T/fifo"
wait
check "... stays a FIFO" test -p "$T/fifo"
check "... and its reader gets the file" cmp -s "$T/from_fifo" "$T/plain.bvh"
ok_if "an output to /dev/null" ab convert "$S" -o /dev/null
check "... leaves /dev/null a device" test -c /dev/null
ln -s "$T/no/such/dir.bvh" "$T/dangling.bvh"
expect_exit 1 "an output through a dangling link is exit 1" ab convert "$S" -o "$T/dangling.bvh"
check "... and the link stays as it was" test -L "$T/dangling.bvh"
cp "$S" "$T/mode.bvh"; chmod 640 "$T/mode.bvh"
ok_if "an output over an existing file" ab convert "$S" --fps 60 -o "$T/mode.bvh"
check "... keeps that file's mode" sh -c "test \"\$(stat -c %a '$T/mode.bvh')\" = 640"

if ! have_py; then
  skip_test "position comparisons" "no python3"
  echo "1..$_n"; exit 0
fi

# Every order on the authored clip and on the CMU clip.
positions_all "$S" "$T/small.json"
for o in XYZ XZY YXZ YZX ZXY ZYX; do
  ab convert "$S" --order "$o" -o "$T/small_$o.bvh" && positions_all "$T/small_$o.bvh" "$T/small_$o.json"
  check "order $o keeps the authored clip's positions" same_positions "$T/small.json" "$T/small_$o.json"
  chans=$(printf '%s' "$o" | sed 's/\(.\)/\1rotation /g; s/ $//')
  check "order $o writes '$chans' on every joint" sh -c "[ \$(grep -c 'CHANNELS.* $chans\$' '$T/small_$o.bvh') -eq 3 ]"
done
if [ -n "$CMU" ]; then
  positions_all "$CMU" "$T/cmu.json"
  for o in XYZ XZY YXZ YZX ZXY ZYX; do
    ab convert "$CMU" --order "$o" -o "$T/cmu_$o.bvh" && positions_all "$T/cmu_$o.bvh" "$T/cmu_$o.json"
    check "CMU in order $o: positions within 1e-4" same_positions "$T/cmu.json" "$T/cmu_$o.json"
  done

  # Resampling: frames that coincide with source frames hit them.
  ab convert "$CMU" --fps 60 -o "$T/f60.bvh" && positions_all "$T/f60.bvh" "$T/f60.json"
  check "--fps 60 holds 120 frames" grep -q '^Frames: 120$' "$T/f60.bvh"
  check "--fps 60: frame k = source frame 2k (1e-4)" mapped "$T/cmu.json" "$T/f60.json" 2 1 1e-4
  ab convert "$CMU" --fps 240 -o "$T/f240.bvh" && positions_all "$T/f240.bvh" "$T/f240.json"
  check "--fps 240 holds 479 frames" grep -q '^Frames: 479$' "$T/f240.bvh"
  check "--fps 240: frame 2k = source frame k (1e-4)" mapped "$T/cmu.json" "$T/f240.json" 1 2 1e-4
  check "--fps 240 midpoints lie near the source path" $PY - "$T/cmu.json" "$T/f240.json" <<'PY'
import json, sys, math
a = json.load(open(sys.argv[1]))["frames"]; b = json.load(open(sys.argv[2]))["frames"]
w = 0
for k in range(3, 478, 2):  # frame 0 is a reference pose, not part of the motion
    for j, p in b[str(k)].items():
        q0, q1 = a[str(k // 2)][j], a[str(k // 2 + 1)][j]
        w = max(w, math.dist(p, [(x + y) / 2 for x, y in zip(q0, q1)]))
assert 0 < w < 0.02, w
PY
  ab convert "$CMU" --fps 30000/1001 -o "$T/ntsc.bvh" && positions_all "$T/ntsc.bvh" "$T/ntsc.json"
  check "--fps 30000/1001 holds 60 frames" grep -q '^Frames: 60$' "$T/ntsc.bvh"
  check "--fps 30000/1001 writes the frame time 1001/30000" grep -q '^Frame Time: 0.0333666666666666' "$T/ntsc.bvh"
  check "--fps 30000/1001: frame 0 = source frame 0" mapped "$T/cmu.json" "$T/ntsc.json" 1 1000 1e-4
  # At 60000/1001 (the CMU motion relabelled) every other frame coincides.
  sed 's/^Frame Time: .*/Frame Time: 0.0166833/' "$CMU" > "$T/cmu_ntsc60.bvh"
  ab convert "$T/cmu_ntsc60.bvh" --fps 30000/1001 -o "$T/ntsc30.bvh" && positions_all "$T/ntsc30.bvh" "$T/ntsc30.json"
  check "60000/1001 -> 30000/1001: frame k = source frame 2k" mapped "$T/cmu.json" "$T/ntsc30.json" 2 1 1e-4
  check "resampled frames between source frames follow the motion" $PY - "$T/cmu.json" "$T/ntsc.json" <<'PY'
import json, sys, math
a = json.load(open(sys.argv[1]))["frames"]; b = json.load(open(sys.argv[2]))["frames"]
w = 0
for k, js in b.items():
    x = int(k) * 1001 / 30000 * 120; f = int(x); u = x - f
    for j, p in js.items():
        q0, q1 = a[str(f)][j], a[str(min(f + 1, 239))][j]
        w = max(w, math.dist(p, [x0 + (x1 - x0) * u for x0, x1 in zip(q0, q1)]))
assert w < 0.02, w
PY
  # At 100 fps every fifth frame falls on a source frame and copies it; the
  # angles must still follow one branch: each frame's triple is the one
  # nearest to the previous frame's, and no channel steps by more than 30
  # degrees (the source's largest step is 7.4; frame 0 is a reference pose).
  ab convert "$CMU" --fps 100 -o "$T/f100.bvh" && positions_all "$T/f100.bvh" "$T/f100.json"
  check "--fps 100: Euler angles stay on one branch, copied frames too" $PY - "$T/f100.bvh" 30 <<'PY'
import sys, math
head, motion = open(sys.argv[1]).read().split("MOTION")
chans, joint = [], None
for w in (l.split() for l in head.splitlines()):
    if w and w[0] in ("ROOT", "JOINT"): joint = w[1]
    if w and w[0] == "CHANNELS": chans += [(joint, c) for c in w[2:]]
rows = [[float(x) for x in l.split()] for l in motion.strip().splitlines()[2:]]
rot = {}
for i, (j, c) in enumerate(chans):
    if c.endswith("rotation"): rot.setdefault(j, []).append(i)
def near(a, ref): return a - 360 * math.floor((a - ref) / 360 + 0.5)
def dist(t, p): return sum((x - y) ** 2 for x, y in zip(t, p))
bad = []
for j, idx in rot.items():
    for f in range(2, len(rows)):
        p, c = [rows[f - 1][i] for i in idx], [rows[f][i] for i in idx]
        other = [near(c[0] + 180, p[0]), near(180 - c[1], p[1]), near(c[2] + 180, p[2])]
        best = min(dist(other, p), dist([near(x, y) for x, y in zip(c, p)], p))
        if max(abs(x - y) for x, y in zip(c, p)) > float(sys.argv[2]) or dist(c, p) > best + 1e-6:
            bad.append((j, f, p, c))
assert not bad, bad[:3]
PY
  check "--fps 100: frame 5k = source frame 6k (1e-4)" mapped "$T/cmu.json" "$T/f100.json" 6 5 1e-4
  ab convert "$CMU" --fps 100 --order XYZ -o "$T/xyz100.bvh" && positions_all "$T/xyz100.bvh" "$T/xyz100.json"
  check "--fps 100: every frame's positions equal those of recomputed XYZ angles (1e-4)" same_positions "$T/f100.json" "$T/xyz100.json"
  ab convert "$CMU" --frames ::2 -o "$T/every2.bvh"
  check "--fps 60 (every frame a copy) writes the source's own values" sh -c "sed '1,/^Frame Time/d' '$T/f60.bvh' > '$T/v60'; sed '1,/^Frame Time/d' '$T/every2.bvh' > '$T/v2'; cmp -s '$T/v60' '$T/v2'"
  ab convert "$CMU" --order XYZ --fps 60 -o "$T/xyz60.bvh" && positions_all "$T/xyz60.bvh" "$T/xyz60.json"
  check "--order XYZ --fps 60 together (1e-4)" mapped "$T/cmu.json" "$T/xyz60.json" 2 1 1e-4

  # Axes: z2y rotates every position; y2z brings them back.
  ab convert "$CMU" --axes z2y -o "$T/up.bvh" && positions_all "$T/up.bvh" "$T/up.json"
  check "--axes z2y maps (x,y,z) to (x,z,-y)" mapped "$T/cmu.json" "$T/up.json" 1 1 1e-4 1 z2y
  ab convert "$T/up.bvh" --axes y2z -o "$T/back.bvh" && positions_all "$T/back.bvh" "$T/back.json"
  check "--axes z2y then y2z gives the positions back" same_positions "$T/cmu.json" "$T/back.json"
  check "--axes keeps the channel names" sh -c "[ \"\$(grep CHANNELS '$CMU' | sed 's/^[[:space:]]*//; s/[[:space:]]*\$//')\" = \"\$(grep CHANNELS '$T/up.bvh' | sed 's/^[[:space:]]*//')\" ]"

  # Scale.
  ab convert "$CMU" --scale 2 -o "$T/s2.bvh" && positions_all "$T/s2.bvh" "$T/s2.json"
  check "--scale 2 doubles every position" mapped "$T/cmu.json" "$T/s2.json" 1 1 1e-4 2
  ab convert "$CMU" --scale 0.5 --axes y2z -o "$T/s05.bvh" && positions_all "$T/s05.bvh" "$T/s05.json"
  check "--scale 0.5 --axes y2z" mapped "$T/cmu.json" "$T/s05.json" 1 1 1e-4 0.5 y2z

  # Channel layouts keep positions.
  ab convert "$CMU" --channels all -o "$T/all.bvh" && positions_all "$T/all.bvh" "$T/all.json"
  check "--channels all puts 6 channels on all 31 joints" sh -c "[ \$(grep -c 'CHANNELS 6' '$T/all.bvh') -eq 31 ]"
  check "--channels all keeps positions" same_positions "$T/cmu.json" "$T/all.json"
  ab convert "$T/all.bvh" --channels root-only -o "$T/ro.bvh" && positions_all "$T/ro.bvh" "$T/ro.json"
  check "--channels root-only: 6 channels on the root only" sh -c "[ \$(grep -c 'CHANNELS 6' '$T/ro.bvh') -eq 1 ] && [ \$(grep -c 'CHANNELS 3' '$T/ro.bvh') -eq 30 ]"
  check "--channels root-only keeps positions" same_positions "$T/cmu.json" "$T/ro.json"

  # Trimming.
  ab convert "$CMU" --frames 10:20 -o "$T/t.bvh" && positions_all "$T/t.bvh" "$T/t.json"
  check "--frames 10:20 keeps 10 frames" grep -q '^Frames: 10$' "$T/t.bvh"
  check "--frames 10:20: frame k = source frame 10+k" $PY - "$T/cmu.json" "$T/t.json" <<'PY'
import json, sys, math
a = json.load(open(sys.argv[1]))["frames"]; b = json.load(open(sys.argv[2]))["frames"]
assert len(b) == 10
for k, js in b.items():
    for j, p in js.items():
        assert math.dist(p, a[str(int(k) + 10)][j]) < 1e-4
PY
  ab convert "$CMU" --frames 100: --fps 60 -o "$T/t60.bvh"
  check "--frames 100: --fps 60 trims first: 70 frames" grep -q '^Frames: 70$' "$T/t60.bvh"
  ab convert "$CMU" --frames -5: -o "$T/tail.bvh"
  check "--frames -5: keeps the last 5 frames" grep -q '^Frames: 5$' "$T/tail.bvh"
  # A step multiplies the period, not its rounding: 0.008333 is 120 fps as
  # printed, so every other frame is 60 fps exactly, not 1/0.016666.
  sed 's/^Frame Time: .*/Frame Time: 0.008333/' "$CMU" > "$T/cmu_6dec.bvh"
  ab convert "$T/cmu_6dec.bvh" --frames ::2 -o "$T/half.bvh"
  check "--frames ::2 of 0.008333 s writes the frame time 1/60" grep -qx 'Frame Time: 0.016666666666666666' "$T/half.bvh"
  check "... which info reads as 60 fps" sh -c "'$AB_BIN' info '$T/half.bvh' | grep -q '^frame time: .* (60 fps)\$'"
  ab convert "$CMU" --frames 1::3 -o "$T/third.bvh"
  check "--frames 1::3 of .0083333 s writes the frame time 1/40" grep -qx 'Frame Time: 0.025' "$T/third.bvh"

  # Lossless, deterministic, standard input and output.
  ab convert "$CMU" -o "$T/r1.bvh"; ab convert "$T/r1.bvh" -o "$T/r2.bvh"
  check "round trip with --order keep is byte-identical the second time" cmp -s "$T/r1.bvh" "$T/r2.bvh"
  expect_exit 0 "round trip keeps every position exactly (diff --tol 0)" ab diff --tol 0 "$CMU" "$T/r1.bvh"
  check "round trip keeps every frame value" sh -c "sed -n '/^MOTION/,\$p' '$CMU' | tail -n +4 | tr -s ' \t' '\n\n' | grep -v '^\$' | awk '{printf \"%.6f\\n\", \$1}' | sed 's/^-0\\.000000\$/0.000000/' > '$T/v0'; sed -n '/^MOTION/,\$p' '$T/r1.bvh' | tail -n +4 | tr ' ' '\n' > '$T/v1'; cmp -s '$T/v0' '$T/v1'"
  ab convert "$CMU" --order YZX --fps 240 --axes z2y -o "$T/d1.bvh"
  ab convert "$CMU" --order YZX --fps 240 --axes z2y -o "$T/d2.bvh"
  check "the same run twice gives the same bytes" cmp -s "$T/d1.bvh" "$T/d2.bvh"
  ab convert "$CMU" --order YZX -o - > "$T/so.bvh"
  check "-o - writes standard output" cmp -s "$T/so.bvh" "$T/cmu_YZX.bvh"
  ab convert - --order YZX -o "$T/si.bvh" < "$CMU"
  check "- reads standard input" cmp -s "$T/si.bvh" "$T/cmu_YZX.bvh"

  # Precision.
  ab convert "$CMU" --precision 3 -o "$T/p3.bvh"
  check "--precision 3 writes 3 decimals" sh -c "sed -n '/^MOTION/,\$p' '$T/p3.bvh' | tail -n +4 | tr ' ' '\n' | grep -qv '^-\\{0,1\\}[0-9]*\\.[0-9][0-9][0-9]\$' && exit 1; exit 0"
  positions_all "$T/p3.bvh" "$T/p3.json"
  check "--precision 3 moves positions by less than 0.05" same_positions_tol "$T/cmu.json" "$T/p3.json" 0.05
  check "--precision 3 changes positions (rounding shows)" sh -c "! $PY '$CMP' '$T/cmu.json' '$T/p3.json' --tol 1e-6 > /dev/null"
  ab convert "$CMU" --precision 12 --order XYZ -o "$T/p12.bvh"; positions_all "$T/p12.bvh" "$T/p12.json"
  check "--precision 12 re-expression matches to 1e-9" same_positions_tol "$T/cmu.json" "$T/p12.json" 1e-9
else
  skip_test "CMU conversions" "no ../shared/testdata"
fi

# Position channels on non-root joints (Blender's export).
if [ -n "$BLX" ]; then
  positions_all "$BLX" "$T/blx.json"
  ab convert "$BLX" --channels root-only -o "$T/blx_ro.bvh" 2> "$T/blx_ro.err"
  positions_all "$T/blx_ro.bvh" "$T/blx_ro.json"
  check "root-only folds Blender's constant position channels into OFFSETs" same_positions "$T/blx.json" "$T/blx_ro.json"
  for o in ZYX YXZ; do
    ab convert "$BLX" --order $o -o "$T/blx_$o.bvh" && positions_all "$T/blx_$o.bvh" "$T/blx_$o.json"
    check "Blender's export in order $o keeps positions" same_positions "$T/blx.json" "$T/blx_$o.json"
  done
fi
# A frame time that is no rounding of a nominal rate is multiplied as
# written, without binary noise: 0.0159 * 3 is 0.0477, not
# 0.047700000000000006.
sed 's/^Frame Time: .*/Frame Time: 0.0159/' "$S" > "$T/odd_rate.bvh"
ab convert "$T/odd_rate.bvh" --frames ::3 -o "$T/odd_rate3.bvh"
check "--frames ::3 of 0.0159 s writes 0.0477" grep -qx 'Frame Time: 0.0477' "$T/odd_rate3.bvh"
check "... and so does --frames 0:1:3, one frame kept" sh -c "'$AB_BIN' convert '$T/odd_rate.bvh' --frames 0:1:3 -o - | grep -qx 'Frame Time: 0.0477'"
check "--frames :2 (step 1) keeps the frame time as read" sh -c "'$AB_BIN' convert '$T/odd_rate.bvh' --frames :2 -o - | grep -qx 'Frame Time: 0.0159'"
# Partial position channels: readers disagree on them (Blender takes 0 for
# a missing component, Assimp ignores the set, three.js adds it to the
# OFFSET), so every position set is written whole, the missing components
# carrying the OFFSET's, which is what anim-bake reads them as.
PP=$AB_ROOT/testdata/bvh/partial_positions.bvh
ab convert "$PP" -o "$T/pp.bvh"
check "partial position sets are written whole, each joint's sequence kept" sh -c "grep CHANNELS '$T/pp.bvh' | sed 's/^[[:space:]]*//' > '$T/pp.ch'; printf '%s\n' 'CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation' 'CHANNELS 6 Yposition Xposition Zposition Zrotation Xrotation Yrotation' 'CHANNELS 6 Zrotation Zposition Xrotation Xposition Yposition Yrotation' | cmp -s - '$T/pp.ch'"
expect_exit 0 "... and every position stays exactly where it was (diff --tol 0)" ab diff --tol 0 "$PP" "$T/pp.bvh"
ab convert "$T/pp.bvh" -o "$T/pp2.bvh"
check "... and converting that again changes nothing" cmp -s "$T/pp.bvh" "$T/pp2.bvh"
ab convert "$PP" --order XYZ -o "$T/pp_xyz.bvh"
check "--order XYZ fills each joint's rotation slots in place" sh -c "grep CHANNELS '$T/pp_xyz.bvh' | sed 's/^[[:space:]]*//' > '$T/ppx.ch'; printf '%s\n' 'CHANNELS 6 Xposition Yposition Zposition Xrotation Yrotation Zrotation' 'CHANNELS 6 Yposition Xposition Zposition Xrotation Yrotation Zrotation' 'CHANNELS 6 Xrotation Zposition Yrotation Xposition Yposition Zrotation' | cmp -s - '$T/ppx.ch'"
expect_exit 0 "... keeping every position (diff)" ab diff "$PP" "$T/pp_xyz.bvh"
# A joint given rotation channels by recomputation keeps its own first.
ab convert "$S" --fps 60 -o "$T/small60.bvh"
check "--fps: two rotation channels become three, the missing axis last" grep -q 'CHANNELS 3 Xrotation Zrotation Yrotation$' "$T/small60.bvh"
# Varying position channels cannot be folded: root-only warns, -q silences it.
sed 's/CHANNELS 2 Xrotation Zrotation/CHANNELS 3 Xposition Xrotation Zrotation/' "$S" |
  awk '/^MOTION/{m=1; print; next} m && /^[-0-9]/ { $7 = (n++) " " $7 } {print}' > "$T/vary.bvh"
run ab convert "$T/vary.bvh" --channels root-only -o "$T/vary_ro.bvh"
case "$ERR" in *"warning:"*"'Mid'"*) _ok "root-only warns about varying position channels" ;;
  *) _notok "root-only warns about varying position channels" "$ERR" ;; esac
run ab convert -q "$T/vary.bvh" --channels root-only -o "$T/vary_ro.bvh"
check "-q silences the warning" test -z "$ERR"
# The written decimals must keep the bones: a skeleton scaled below them
# warns (the file's OFFSETs would all be 0), one they keep does not.
run ab convert "$S" --scale 1e-7 -o "$T/s7.bvh"
case "$RC:$ERR" in 0:*"warning:"*"OFFSETs change by more than"*"raise --precision"*) _ok "--scale 1e-7 warns that the OFFSETs are lost" ;;
  *) _notok "--scale 1e-7 warns that the OFFSETs are lost" "exit $RC" "$ERR" ;; esac
run ab convert "$S" --scale 1e-7 --precision 15 -o "$T/s7.bvh"
check "... not with --precision 15" test -z "$ERR"
run ab convert "$S" --scale 0.001 -o "$T/s3.bvh"
check "... nor at --scale 0.001" test -z "$ERR"
# A frame whose joints add up past the largest number is refused, as every
# reader refuses it, and nothing is written.
awk '/^MOTION/{m=1} m && /^[-0-9]/ && !d { $1 = "1.7e308"; d = 1 } {print}' "$S" |
  sed 's/OFFSET 0 3 0/OFFSET 1e308 3 0/' > "$T/huge.bvh"
expect_exit 1 "positions refuse a frame past the largest number" ab positions "$T/huge.bvh"
rm -f "$T/huge_c.bvh"
expect_exit 1 "... and convert refuses it too" ab convert "$T/huge.bvh" --fps 50 -o "$T/huge_c.bvh"
expect_diag "... naming the file" "$T/huge.bvh"
check "... writing nothing" test ! -e "$T/huge_c.bvh"
echo "1..$_n"
