#!/bin/sh
# anim-bake render and the image branch of anim-bake diff: usage errors,
# bad input (exit 1, nothing written), outputs (PNG size and channels, EXR
# that exrinfo accepts, AOV channels, determinism, standard output,
# atomicity), and the golden images (tests/golden/).
. tests/cli/lib.sh
. tests/golden/golden.sh
golden_env

R=$AB_ROOT
STAND=$R/config/default/keyframes/stand.bvh
WALK=$R/config/default/keyframes/walk_slowest_left.bvh
CMU=$(need_shared cmu/01_01_first240.bvh)
PROT=$(need_shared thesis/models/protagonist.fbx)
OBST=$(need_shared thesis/models/obstacle.obj)
KEYS=$(need_shared thesis/animations/protagonist/keyframes/stand.bvh)

# Nothing at all under a folder (files or temporaries).
empty_dir() { [ ! -e "$1" ] || [ -z "$(ls -A "$1")" ]; }
# Big-endian 32-bit number at a byte offset of a file.
be32() { od -An -tu1 -j "$2" -N4 "$1" | awk '{print $1 * 16777216 + $2 * 65536 + $3 * 256 + $4}'; }

# ---- usage errors (exit 2), before anything is read ----------------------
expect_exit 0 "--help exits 0" ab render --help
case "$OUT" in *"usage: anim-bake render"*) _ok "--help prints usage" ;; *) _notok "--help prints usage" "$OUT" ;; esac
expect_exit 2 "no motion" ab render --png "$T/u/a.png"
expect_exit 2 "no output" ab render "$STAND"
expect_exit 2 "unknown option" ab render "$STAND" --png "$T/u/a.png" --glow
expect_exit 2 "unknown effect" ab render "$STAND" --png "$T/u/a.png" --effects ssao,glow
case "$ERR" in *"unknown effect 'glow'"*) _ok "the unknown effect is named" ;; *) _notok "the unknown effect is named" "$ERR" ;; esac
expect_exit 2 "none in a list of effects" ab render "$STAND" --png "$T/u/a.png" --effects none,shadows
case "$ERR" in *"--effects none stands alone"*) _ok "... says it stands alone" ;; *) _notok "... says it stands alone" "$ERR" ;; esac
expect_exit 2 "size 0" ab render "$STAND" --png "$T/u/a.png" --size 0x10
expect_exit 2 "size without x" ab render "$STAND" --png "$T/u/a.png" --size 640
expect_exit 2 "size beyond 4096" ab render "$STAND" --png "$T/u/a.png" --size 5000x100
expect_exit 2 "huge size" ab render "$STAND" --png "$T/u/a.png" --size 100000x100000
expect_exit 2 "bad camera" ab render "$STAND" --png "$T/u/a.png" --camera fixed:1,2:0,0,0
# A wide %d gives whole names (a width of 100 once cut them at 63
# characters, and every frame went to one file); the PNG and the EXR of a
# frame may not share a name.
rm -rf "$T/pw"
awk '/^Frames:/ { print "Frames: 2"; next } { print } END { print last } { last = $0 }' "$STAND" > "$T/stand2.bvh"
ok_if "--png and --exr with %0100d" ab render "$T/stand2.bvh" --frames 0,1 --size 8x8 --png "$T/pw/%0100d.png" --exr "$T/pw/%0100d.exr" -q
check "... write four files, each name whole" sh -c "[ \$(ls '$T/pw' | grep -c '^0\{99\}[01]\.\(png\|exr\)\$') -eq 4 ]"
expect_exit 2 "--png and --exr naming the same file" ab render "$STAND" --frames 0 --png "$T/u/same.png" --exr "$T/u/same.png"
# A motion past what 32-bit rendering holds is refused, not drawn empty.
ab convert "$STAND" --scale 1e20 --precision 0 -o "$T/huge.bvh" 2>/dev/null
rm -rf "$T/hg"
expect_exit 1 "a motion 1e20 units out is bad input" ab render "$T/huge.bvh" --png "$T/hg/a.png" --size 8x8
case "$ERR" in *"past the 1e+18 that 32-bit rendering holds"*) _ok "... that says why" ;; *) _notok "... that says why" "$ERR" ;; esac
check "... and writes nothing" empty_dir "$T/hg"
expect_exit 2 "a fixed camera's eye on its target" ab render "$STAND" --png "$T/u/a.png" --camera fixed:0,0,0:0,0,0
case "$ERR" in *"eye apart from the target"*) _ok "... says why" ;; *) _notok "... says why" "$ERR" ;; esac
expect_exit 2 "fov 0" ab render "$STAND" --png "$T/u/a.png" --fov 0
expect_exit 2 "exposure 0" ab render "$STAND" --png "$T/u/a.png" --exposure 0
expect_exit 2 "unknown AOV" ab render "$STAND" --exr "$T/u/a.exr" --aov albedo
expect_exit 2 "AOV without --exr" ab render "$STAND" --png "$T/u/a.png" --aov depth
expect_exit 2 "up axis x" ab render "$STAND" --png "$T/u/a.png" --up x
expect_exit 2 "two %d in a name" ab render "$STAND" --png "$T/u/%d_%d.png"
expect_exit 2 "malformed frames" ab render "$STAND" --png "$T/u/a.png" --frames 1:2:0
expect_exit 2 "both outputs on stdout" ab render "$STAND" --png - --exr -
check "usage errors write nothing" empty_dir "$T/u"

# ---- bad input (exit 1), nothing written ---------------------------------------
expect_exit 1 "missing motion" ab render "$T/none.bvh" --png "$T/b/a.png"
expect_diag "missing motion names the file" "$T/none.bvh"
printf 'HIERARCHY\nROOT a\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Xrotation\n' > "$T/bad.bvh"
expect_exit 1 "malformed motion" ab render "$T/bad.bvh" --png "$T/b/a.png"
expect_exit 1 "frame outside the clip" ab render "$STAND" --frames 5 --png "$T/b/%d.png"
case "$ERR" in *"outside the clip"*) _ok "frame error says why" ;; *) _notok "frame error says why" "$ERR" ;; esac
expect_exit 1 "frame range outside the clip" ab render "$STAND" --frames 3:9 --png "$T/b/%d.png"
expect_exit 2 "several frames need a %d" ab render "$WALK" --frames 0,0 --png "$T/b/a.png"
if [ -n "$OBST" ]; then
  expect_exit 1 "model with no skin" ab render "$STAND" --model "$OBST" --png "$T/b/a.png"
  case "$ERR" in *"no skin"*) _ok "no-skin error says why" ;; *) _notok "no-skin error says why" "$ERR" ;; esac
else
  skip_test "model with no skin" "no shared test data"
fi
if [ -n "$PROT" ]; then
  expect_exit 1 "motion that does not fit the model" ab render "$R/testdata/golden/bcn_pose.bvh" --model "$PROT" --png "$T/b/a.png"
  case "$ERR" in *"does not fit the model"*) _ok "misfit error says why" ;; *) _notok "misfit error says why" "$ERR" ;; esac
  # A motion whose joint 'hip' sits under another joint than in the model.
  printf 'HIERARCHY\nROOT chest\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n\tJOINT hip\n\t{\n\t\tOFFSET 0 -5 0\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 -5 0\n\t\t}\n\t}\n}\nMOTION\nFrames: 1\nFrame Time: 0.04\n0 0 0 0 0 0 0 0 0\n' > "$T/swap.bvh"
  expect_exit 1 "contradicting hierarchies" ab render "$T/swap.bvh" --model "$PROT" --png "$T/b/a.png"
  case "$ERR" in *"'chest' is under"*|*"'hip' is under"*) _ok "hierarchy error names the joint" ;; *) _notok "hierarchy error names the joint" "$ERR" ;; esac
  expect_exit 1 "missing model" ab render "$STAND" --model "$T/none.fbx" --png "$T/b/a.png"
  # A CMU motion shares only Neck and Head with the protagonist: it poses her
  # (it fits, as far as names go), with a warning that it is most likely not
  # her motion; the model's own motion draws without one.
  CMU=$(need_shared cmu/01_01_first240.bvh)
  ok_if "a motion sharing two joint names renders" ab render "$CMU" --frames 0 --model "$PROT" --size 64x48 --effects none --png "$T/few_%d.png"
  case "$ERR" in *"warning: only 2 of the motion's 31 joints"*) _ok "... with a warning naming how few" ;; *) _notok "... with a warning naming how few" "$ERR" ;; esac
  PSTAND=$(need_shared thesis/animations/protagonist/keyframes/stand.bvh)
  ok_if "the model's own motion" ab render "$PSTAND" --frames 0 --model "$PROT" --size 64x48 --effects none --png "$T/own_%d.png"
  case "$ERR" in *"warning:"*) _notok "... renders without a warning" "$ERR" ;; *) _ok "... renders without a warning" ;; esac
else
  skip_test "motion that does not fit the model" "no shared test data"
fi
check "bad input writes nothing" empty_dir "$T/b"

# ---- outputs ------------------------------------------------------------------------
ok_if "render PNG and EXR with AOVs" ab render "$WALK" --size 64x48 --effects all \
  --png "$T/o/f%03d.png" --exr "$T/o/f%03d.exr" --aov depth,normal,velocity
check "PNG written (folder created)" test -f "$T/o/f000.png"
check "PNG is 64x48" sh -c "[ $(be32 "$T/o/f000.png" 16) -eq 64 ] && [ $(be32 "$T/o/f000.png" 20) -eq 48 ]"
check "PNG is 8-bit RGB" sh -c "[ \"$(od -An -tu1 -j 24 -N2 "$T/o/f000.png" | tr -s ' ')\" = ' 8 2' ]"
if command -v exrinfo > /dev/null 2>&1; then
  run exrinfo -s "$T/o/f000.exr"
  if [ "$RC" -eq 0 ]; then _ok "exrinfo -s accepts the EXR"; else _notok "exrinfo -s accepts the EXR" "$OUT" "$ERR"; fi
  for ch in "'A': half" "'R': half" "'Z': float" "'normal.X': half" "'normal.Z': half" "'velocity.Y': half" "64 x 48"; do
    case "$OUT" in *"$ch"*) _ok "EXR has $ch" ;; *) _notok "EXR has $ch" "$OUT" ;; esac
  done
else
  skip_test "exrinfo -s accepts the EXR" "exrinfo (Debian package openexr) not installed"
fi
ok_if "same input, same bytes" ab render "$WALK" --size 64x48 --effects all \
  --png "$T/o2/f%03d.png" --exr "$T/o2/f%03d.exr" --aov depth,normal,velocity
check "PNG bytes repeat" cmp -s "$T/o/f000.png" "$T/o2/f000.png"
check "EXR bytes repeat" cmp -s "$T/o/f000.exr" "$T/o2/f000.exr"
check "no temporary files left" sh -c "! ls '$T/o' | grep -q tmp"
ab render "$STAND" -q --size 32x32 --png - > "$T/stdout.png"
check "--png - writes a PNG to standard output" sh -c "[ $(be32 "$T/stdout.png" 16) -eq 32 ] && od -An -c -N4 '$T/stdout.png' | grep -q 'P   N   G'"
ok_if "--up z, a fixed camera and no effects" ab render "$STAND" -q --size 32x32 --up z --effects none \
  --camera fixed:0,-4,1:0,0,1 --fov 40 --exposure 0.5 --png "$T/z.png"
if [ -n "$CMU" ]; then
  ok_if "several frames of a clip" ab render "$CMU" -q --size 32x24 --frames 0:30:10 --camera orbit --png "$T/m/%04d.png"
  check "one file per source frame" sh -c "[ \"$(ls "$T/m" | tr '\n' ' ')\" = '0000.png 0010.png 0020.png ' ]"
  # A frame that cannot be written: no frame goes in place, and a file
  # from an earlier run keeps its content.
  mkdir -p "$T/a/0010.png/x"
  printf 'EARLIER\n' > "$T/a/0000.png"
  expect_exit 1 "a failing frame fails the run" ab render "$CMU" -q --size 32x24 --frames 0:20:10 --png "$T/a/%04d.png"
  check "no frame went in place" sh -c "[ \"$(ls "$T/a" | tr '\n' ' ')\" = '0000.png 0010.png ' ]"
  check "the earlier run's frame keeps its content" grep -q EARLIER "$T/a/0000.png"
  case "$ERR" in *"no file was changed"*) _ok "the failure says no file was changed" ;; *) _notok "the failure says no file was changed" "$ERR" ;; esac
else
  skip_test "several frames of a clip" "no shared test data"
fi

# ---- far from the origin ---------------------------------------------------------------
# The same scene and motion moved 10 km along X and 30 km along Z draw the
# same picture as at the origin: the renderer draws relative to a local
# origin, so the GPU's floats do not round the mesh, the camera or the
# shadows (drawn in world coordinates, 30 km out, the mesh wobbled and the
# shadows broke up). The offsets are multiples of the ground checker's
# period (the default character's height, 1.71), so its world-fixed pattern
# matches too. Two frames, so motion blur and velocity take part.
far_motion() { # DX DZ: the walk pose, a second frame 3 cm on, moved by (DX, 0, DZ)
  awk -v dx="$1" -v dz="$2" '
    /^Frames:/ { print "Frames: 2"; next }
    frames && NF { x = $1; z = $3
      for (k = 0; k < 2; k++) { $1 = sprintf("%.17g", x + dx); $3 = sprintf("%.17g", z + dz + 0.03 * k); print }
      next }
    /^Frame Time:/ { frames = 1 }
    { print }' "$WALK"
}
far_scene() { # DX DZ: a ground plane, a beam and a wall around the figure, moved by (DX, 0, DZ)
  awk -v dx="$1" -v dz="$2" 'BEGIN {
    p = "%.17g %.17g %.17g"
    printf "<Scene unit=\"1\" up=\"y\">\n\t<Character position=\"" p "\"/>\n\t<Static>\n", dx, 0, dz
    printf "\t\t<Plane name=\"ground\" position=\"" p "\" normal=\"0 1 0\"/>\n", dx, 0, dz
    printf "\t\t<Box name=\"beam\" position=\"" p "\" size=\"3 0.3 0.4\"/>\n", dx, 1.9, dz - 0.6
    printf "\t\t<Box name=\"wall\" position=\"" p "\" size=\"0.1 2.4 3\"/>\n", dx - 0.7, 1.2, dz
    printf "\t</Static>\n</Scene>\n" }'
}
FAR_X=10000.08 FAR_Z=30000.24 # 5848 and 17544 checker periods
far_motion 0 0 > "$T/far0.bvh"
far_scene 0 0 > "$T/far0.xml"
far_motion $FAR_X $FAR_Z > "$T/far1.bvh"
far_scene $FAR_X $FAR_Z > "$T/far1.xml"
for k in 0 1; do
  ok_if "a scene $([ $k = 0 ] && echo at the origin || echo '30 km out') renders" ab render "$T/far$k.bvh" -q --frames 1 --size 160x120 \
    --scene "$T/far$k.xml" --png "$T/far$k.png" --exr "$T/far$k.exr" --aov depth,normal,velocity
done
# Measured: at most 2 steps in a pixel, PSNR above 70 dB (before: PSNR 30 dB).
ok_if "... 30 km out, the same picture as at the origin" ab diff "$T/far0.png" "$T/far1.png" --max 16 --psnr 55 --percent 2
ok_if "... with the same depth, normals and velocity" ab diff "$T/far0.exr" "$T/far1.exr" --psnr 55

# ---- scenes and characters -------------------------------------------------------------
ok_if "--scene draws the scene's objects" ab render "$STAND" -q --size 48x48 --scene "$R/config/default/scene.xml" --png "$T/s1.png"
ab render "$STAND" -q --size 48x48 --png "$T/s0.png"
check "the scene changes the picture" sh -c "! cmp -s '$T/s0.png' '$T/s1.png'"
printf '<Scene unit="1" up="y">\n\t<Static>\n\t\t<Box name="b" position="0 0 0" size="1 oops 1"/>\n\t</Static>\n</Scene>\n' > "$T/bad_scene.xml"
expect_exit 1 "a bad scene is bad input" ab render "$STAND" --scene "$T/bad_scene.xml" --png "$T/b2/a.png"
expect_diag "the scene error has a location" "$T/bad_scene.xml:3:34"
expect_exit 1 "a missing character folder is bad input" ab render "$STAND" --config "$T/nochar" --png "$T/b2/a.png"
# A scene's missing character folder or model: located at the attribute
# naming it; --config stands in for the scene's folder.
SB=$R/testdata/scenes/bad
for c in "missing_config.xml 3:13" "missing_model.xml 4:13" "missing_model_of_character.xml 3:40"; do
  f=${c% *} loc=${c#* }
  expect_exit 1 "a scene's $f is bad input" ab render "$STAND" -q --size 8x8 --scene "$SB/$f" --png "$T/b2/a.png"
  expect_diag "... located at the attribute" "$SB/$f:$loc"
done
# Every error of the scene and of its character, each at its place and no
# other; a <Character> with an error names no folder to check; --config is
# checked whatever the scene holds. Nothing is written.
motion_render_errors() { # MOTION NAME OPTIONS LOC...: LOC relative to $SB, or absolute
  motion=$1 what=$2 opts=$3
  shift 3
  expect_exit 1 "$what is bad input" ab render "$motion" -q --size 8x8 $opts --png "$T/b2/a.png" --exr "$T/b2/a.exr"
  for loc in "$@"; do
    case $loc in /*) ;; *) loc=$SB/$loc ;; esac
    expect_diag "... reports $loc" "$loc"
  done
  check "... and $# error(s) in all" [ "$(printf '%s\n' "$ERR" | grep -c ': error: ')" -eq $# ]
}
render_errors() { motion_render_errors "$STAND" "$@"; }
C=../../config/chars/many_files
CHAR_ERRORS="$C/bones.cfg:2:32 $C/bones.cfg:3:8 $C/actions.cfg:3:23 $C/actions.cfg:8:13 $C/../../good/keyframes/broken.bvh:12:20"
render_errors "a scene with two errors" "--scene $SB/two_errors.xml" two_errors.xml:5:38 two_errors.xml:8:9
render_errors "a bad scene with a bad character" "--scene $SB/character_errors.xml" character_errors.xml:6:10 $CHAR_ERRORS
render_errors "an error in <Character>" "--scene $SB/character_element_error.xml" character_element_error.xml:4:52
render_errors "a bad scene with a bad --config" "--scene $SB/two_errors.xml --config $SB/$C" two_errors.xml:5:38 two_errors.xml:8:9 $CHAR_ERRORS
# A bad motion, or a frame selection outside it, does not keep the errors of
# the scene and the character from being reported.
BADBVH=$R/testdata/bvh/bad/channel_twice.bvh
motion_render_errors "$BADBVH" "a bad motion with a bad scene and character" "--scene $SB/character_errors.xml" \
  "$BADBVH:5:63" character_errors.xml:6:10 $CHAR_ERRORS
motion_render_errors "$BADBVH" "a bad motion with a bad --config" "--config $SB/$C" "$BADBVH:5:63" $CHAR_ERRORS
motion_render_errors "$BADBVH" "a bad motion with a good scene" "--scene $R/config/default/scene.xml" "$BADBVH:5:63"
motion_render_errors "$STAND" "frames outside the motion with a bad scene" "--frames 5 --scene $SB/two_errors.xml" \
  "$STAND" two_errors.xml:5:38 two_errors.xml:8:9
case "$ERR" in *"frame 5 is outside the clip"*) _ok "... and the frame selection is reported" ;;
  *) _notok "... and the frame selection is reported" "$ERR" ;; esac
# The scene checked as a bake checks it (the same loader): for each bad scene
# render reports exactly the errors bake reports, a <Play> of an action the
# character lacks and a bad limits.cfg included.
mkdir -p "$T/lim"
cp -R "$R/testdata/config/good/." "$T/lim/"
printf '<Limits>\n\t<Ball alias="NO_SUCH" cone="60"/>\n</Limits>\n' > "$T/lim/limits.cfg"
printf '<Scene>\n\t<Character config="lim"/>\n</Scene>\n' > "$T/bad_limits.xml"
for f in "$SB"/*.xml "$T/bad_limits.xml"; do
  n=$(basename "$f")
  ab bake "$f" -o "$T/b2/x.bvh" 2> "$T/bake.err"
  grep ': error: ' "$T/bake.err" > "$T/bake.e"
  expect_exit 1 "render --scene $n is bad input" ab render "$STAND" -q --size 8x8 --scene "$f" --png "$T/b2/a.png"
  printf '%s\n' "$ERR" | grep ': error: ' > "$T/render.e"
  if [ -s "$T/bake.e" ] && cmp -s "$T/bake.e" "$T/render.e"; then
    _ok "... with the errors bake reports"
  else
    _notok "... with the errors bake reports" "bake: $(cat "$T/bake.e")" "render: $(cat "$T/render.e")"
  fi
done
render_errors "an unknown action of --config's character" "--scene $SB/unknown_action.xml --config $R/testdata/config/good" \
  unknown_action.xml:4:3
ok_if "--config stands in for a scene's missing folder" ab render "$STAND" -q --size 8x8 --scene "$SB/missing_config.xml" --config "$R/testdata/config/good" --png "$T/s_over.png"
check "bad scenes and characters write nothing" empty_dir "$T/b2"
ok_if "--config with the default character" ab render "$STAND" -q --size 48x48 --config "$R/config/default" --png "$T/c0.png"
check "the default character folder draws what the bare motion draws" cmp -s "$T/c0.png" "$T/s0.png"
PDIR=$(need_shared thesis/animations/protagonist/bones.cfg)
if [ -n "$PROT" ] && [ -n "$PDIR" ]; then
  # Joints named by the character's aliases (R_COLLAR, R_U_ARM) pose the model's rCollar and rShldr.
  printf 'HIERARCHY\nROOT R_COLLAR\n{\n\tOFFSET 0 0 30\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n\tJOINT R_U_ARM\n\t{\n\t\tOFFSET 0 0 5\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 0 5\n\t\t}\n\t}\n}\nMOTION\nFrames: 1\nFrame Time: 0.04\n0 0 30 0 0 0 0 30 0\n' > "$T/alias.bvh"
  expect_exit 1 "alias names alone do not fit the model" ab render "$T/alias.bvh" --model "$PROT" --png "$T/b3/a.png"
  ok_if "--config maps alias names onto the model" ab render "$T/alias.bvh" -q --size 48x48 --config "$(dirname "$PDIR")" --model "$PROT" --png "$T/al.png"
else
  skip_test "--config maps alias names onto the model" "no shared test data"
fi

# ---- the follow camera ---------------------------------------------------------
# Planned over the whole clip: it frames the character's bounds at any aspect
# ratio and keeps out of the scene's geometry. Silhouettes come from the depth
# AOV against a scene where nothing else is in view.
IMG="python3 $R/tests/cli/image_check.py"
SKY=$R/testdata/scenes/sky_only.xml
image_check() { # NAME CHECK ARGS...: image_check.py's verdict as one TAP line
  name=$1; shift
  run $IMG "$@"
  if [ "$RC" -eq 0 ]; then _ok "$name"; else _notok "$name" "$OUT" "$ERR"; fi
}
# camera_in_scene NAME BVH SCENE EVERY FRAME [RENDER OPTION...]: renders every
# EVERY-th frame of BVH in SCENE at 80x60 into $T/NAME/; each shows more than
# a wall (100 colours), and frame FRAME rendered alone is that frame of the run
camera_in_scene() {
  cname=$1 cbvh=$2 cscene=$3 every=$4 one=$5; shift 5
  ok_if "render $cname" ab render "$cbvh" -q --scene "$cscene" --effects none --size 80x60 \
    --frames "::$every" --png "$T/$cname/%03d.png" "$@"
  image_check "... the camera sees more than a wall" colours 100 "$T/$cname"/*.png
  ab render "$cbvh" -q --scene "$cscene" --effects none --size 80x60 --frames "$one" \
    --png "$T/$cname.one.png" "$@"
  check "... a frame alone is that frame of the longer run" \
    cmp -s "$T/$cname/$(printf %03d "$one").png" "$T/$cname.one.png"
}
for s in 320x240 240x320 640x360; do
  ok_if "the default walk at $s" ab render "$WALK" -q --scene "$SKY" --effects none --size $s \
    --exr "$T/fw_$s.exr" --aov depth
  image_check "... is in the picture, clear of its edges" framed 2 0.02 "$T/fw_$s.exr"
done
# A dead end that leaves no room in front: the eye is never in the figure
# (test_follow's test_dead_end measures it), and a frame while the camera
# turns to the open side is that frame of the longer run.
DE=$R/testdata/scenes/dead_end.xml
ok_if "bake a walk into a dead end" ab bake -q "$DE" -o "$T/dead_end.bvh"
camera_in_scene dead_end_follow "$T/dead_end.bvh" "$DE" 30 90
if [ -n "$PROT" ]; then
  TH=$R/testdata/scenes/thesis.xml
  ok_if "bake the reference scene" ab bake -q "$TH" -o "$T/thesis.bvh"
  camera_in_scene thesis_follow "$T/thesis.bvh" "$TH" 50 150
  for s in 320x240 240x320; do
    ok_if "the protagonist's walk at $s" ab render "$T/thesis.bvh" -q --model "$PROT" --scene "$SKY" \
      --effects none --size $s --frames ::40 --exr "$T/fp_$s/%03d.exr" --aov depth
    image_check "... is in the picture, feet and all, at every frame" framed 2 0.02 "$T/fp_$s"/*.exr
  done
else
  skip_test "the follow camera in the reference scene" "no shared test data"
fi

# ---- the orbit camera ----------------------------------------------------------
# Its path is kept out of the scene's geometry as the follow camera's is: a
# wall inside its circle, which it passed behind (the frame all wall), it
# comes in front of. test_follow's test_orbit_in_front_of_a_wall measures
# where the eye goes.
OW=$R/testdata/scenes/orbit_wall.xml
ok_if "bake a character standing beside a wall" ab bake -q "$OW" -o "$T/orbit_wall.bvh"
camera_in_scene orbit_wall "$T/orbit_wall.bvh" "$OW" 10 40 --camera orbit
# Down a corridor, away from the middle of the walk the orbit circles: the
# eye comes in toward the character, not toward that middle, so every frame
# shows the character (its skirt), not only the walls. test_follow's
# test_orbit_down_a_corridor measures where the eye goes.
OC=$R/testdata/scenes/orbit_corridor.xml
ok_if "bake a walk down a corridor" ab bake -q "$OC" -o "$T/orbit_corridor.bvh"
camera_in_scene orbit_corridor "$T/orbit_corridor.bvh" "$OC" 40 200 --camera orbit
ok_if "render the corridor's orbit larger" ab render "$T/orbit_corridor.bvh" -q --scene "$OC" \
  --camera orbit --effects none --size 160x120 --frames ::20 --png "$T/orbit_corridor_l/%03d.png"
image_check "... the character is in every frame" skirt 10 "$T/orbit_corridor_l"/*.png

# ---- diff on images ---------------------------------------------------------------
cp "$T/o/f000.png" "$T/d1.png"
expect_exit 0 "diff: identical PNGs" ab diff "$T/o/f000.png" "$T/d1.png"
expect_exit 1 "diff: different PNGs" ab diff "$T/o/f000.png" "$T/z.png"
case "$OUT" in *"differ"*) _ok "diff says they differ" ;; *) _notok "diff says they differ" "$OUT" ;; esac
ab render "$WALK" -q --size 64x48 --effects all --exposure 1.02 --png "$T/d2.png"
expect_exit 1 "diff: a slight exposure change differs exactly" ab diff "$T/o/f000.png" "$T/d2.png"
expect_exit 0 "diff: within --max 255" ab diff "$T/o/f000.png" "$T/d2.png" --max 255
expect_exit 1 "diff: --percent 0 fails" ab diff "$T/o/f000.png" "$T/d2.png" --max 255 --percent 0
expect_exit 0 "diff: --psnr 20 passes" ab diff "$T/o/f000.png" "$T/d2.png" --psnr 20
expect_exit 1 "diff: --psnr 200 fails" ab diff "$T/o/f000.png" "$T/d2.png" --psnr 200
expect_exit 1 "diff: --json" ab diff "$T/o/f000.png" "$T/d2.png" --json --heatmap "$T/hm.png"
case "$OUT" in *'"pass":false'*'"width":64'*'"psnr":'*) _ok "diff --json has the metrics" ;; *) _notok "diff --json has the metrics" "$OUT" ;; esac
check "diff --heatmap writes an RGB PNG" sh -c "[ $(be32 "$T/hm.png" 16) -eq 64 ]"
expect_exit 0 "diff: identical EXRs with --abs 0" ab diff "$T/o/f000.exr" "$T/o2/f000.exr" --abs 0
ab render "$WALK" -q --size 64x48 --effects all --exr "$T/e.exr"
expect_exit 1 "diff: EXRs with different channels differ" ab diff "$T/o/f000.exr" "$T/e.exr"
expect_exit 1 "diff: different sizes differ" ab diff "$T/o/f000.png" "$T/stdout.png"
expect_exit 2 "diff: PNG against EXR is trouble" ab diff "$T/o/f000.png" "$T/e.exr"
cp "$T/e.exr" "$T/exr_named.png"
expect_exit 2 "diff: an EXR named .png against a PNG is trouble" ab diff "$T/exr_named.png" "$T/o/f000.png"
expect_diag "... naming the file whose name belies it" "$T/exr_named.png"
expect_exit 2 "diff: missing image is trouble" ab diff "$T/o/f000.png" "$T/none.png"
expect_exit 2 "diff: bad threshold" ab diff "$T/o/f000.png" "$T/d1.png" --max -1
expect_exit 2 "diff: --max above 255 for PNG" ab diff "$T/o/f000.png" "$T/d2.png" --max 256
case "$ERR" in *"--max must be a number in 0..255 for PNG"*) _ok "... is a usage error naming the range" ;;
  *) _notok "... is a usage error naming the range" "$ERR" ;; esac
# 16-bit PNGs are compared at their depth: one 16-bit step differs (it
# rounds away in 8 bits), and an 8-bit image equals its 16-bit copy (v * 257).
$IMG fill 16 "$T/d16a.png" 4 3 25600 1000 65535
$IMG fill 16 "$T/d16b.png" 4 3 25601 1000 65535
$IMG fill 8 "$T/d8.png" 4 3 100 20 255
$IMG fill 16 "$T/d8as16.png" 4 3 25700 5140 65535
expect_exit 0 "diff: a 16-bit PNG is identical to itself" ab diff "$T/d16a.png" "$T/d16a.png"
expect_exit 1 "diff: 16-bit PNGs one 16-bit step apart differ" ab diff "$T/d16a.png" "$T/d16b.png"
check "... by 1/257 of an 8-bit step" grep -q "max difference  0.00389105058 at pixel (0, 0) channel R" "$T/.out"
expect_exit 0 "... and pass --max 0.004" ab diff "$T/d16a.png" "$T/d16b.png" --max 0.004
expect_exit 0 "diff: an 8-bit PNG equals its 16-bit copy" ab diff "$T/d8.png" "$T/d8as16.png"
expect_exit 2 "diff: --abs above 255 for PNG" ab diff "$T/o/f000.png" "$T/d2.png" --abs 1e6
expect_exit 0 "diff: EXRs take --abs above 255" ab diff "$T/o/f000.exr" "$T/o2/f000.exr" --abs 1000
expect_exit 2 "diff: not an image" ab diff "$STAND.png" "$T/d1.png"

# ---- golden images ---------------------------------------------------------------------
golden_case() {
  name=$1 needs=$2; shift 2
  if [ "$needs" != - ] && [ -z "$(need_shared "$needs")" ]; then
    skip_test "golden $name" "no shared test data"
    return
  fi
  if ! r=$(golden_render "$T/g_$name.png" "$@" 2> "$T/g.err"); then
    _notok "golden $name" "render failed" "$(cat "$T/g.err")"
    return
  fi
  if golden_compare "$name" "$T/g_$name.png" "$r"; then
    _ok "golden $name"
  else
    _notok "golden $name" "$GOLDEN_WHY"
  fi
}
# A glTF whose nodes have no names: the model reader calls node N
# "nodes[N]", Blender "Node_N", and a motion Blender wrote for the model
# (its joints Node_N) drives it as one named as the reader names them.
RIG=$(need_shared rigged/RiggedFigure/RiggedFigure.gltf)
if [ -n "$RIG" ]; then
  ok_if "a glTF with unnamed nodes converts" ab convert "$RIG" --clip clip0 -o "$T/rig_nodes.bvh" -q
  sed 's/nodes\[\([0-9]*\)\]/Node_\1/g' "$T/rig_nodes.bvh" > "$T/rig_blender.bvh"
  ok_if "... its clip renders" ab render "$T/rig_nodes.bvh" --model "$RIG" --frames 600 --size 64x48 --effects none --png "$T/rig_a_%d.png" -q
  ok_if "... and with Blender's names for its nodes" ab render "$T/rig_blender.bvh" --model "$RIG" --frames 600 --size 64x48 --effects none --png "$T/rig_b_%d.png" -q
  check "... the same picture" cmp -s "$T/rig_a_600.png" "$T/rig_b_600.png"
else
  skip_test "a glTF with unnamed nodes" "../shared/testdata is not there"
fi
golden_each golden_case
echo "1..$_n"
