#!/bin/sh
# Model files in info and convert: the reference protagonist.fbx's embedded
# clips listed, converted to BVH (one, and all into a folder), and read back
# to the joint positions computed from the FBX directly.
. tests/cli/lib.sh

FBX=$(need_shared thesis/models/protagonist.fbx)
PY=python3; [ -x /usr/bin/python3 ] && PY=/usr/bin/python3
CMP=$AB_SHARED/tools/crosscheck/compare_positions.py
# same_positions A.json B.json TOL: the crosscheck comparer, its report as TAP comments.
same_positions() {
  _out=$("$PY" "$CMP" "$1" "$2" --tol "$3" 2>&1); _rc=$?
  printf '%s\n' "$_out" | sed 's/^/# /'
  return $_rc
}

# Clip names (testdata/models/clip_names.gltf): rig|bend alt|bend rig|wave
# mesh|wave twist rig|twist; mesh|wave animates only the mesh's node.
G=$AB_ROOT/testdata/models/clip_names.gltf
ok_if "every clip of the authored glTF" ab convert "$G" --clip all -o "$T/names/" -q
ok_if "a clip by its full name" ab convert "$G" --clip "rig|bend" -o "$T/n.bvh"
check "the full name is that clip" cmp -s "$T/n.bvh" "$T/names/rig_bend.bvh"
rm -f "$T/n.bvh"
ok_if "a clip by the part after '|'" ab convert "$G" --clip wave -o "$T/n.bvh"
check "wave is rig|wave: mesh|wave animates no joint" cmp -s "$T/n.bvh" "$T/names/rig_wave.bvh"
check "rig|wave and mesh|wave differ" sh -c "! cmp -s '$T/names/rig_wave.bvh' '$T/names/mesh_wave.bvh'"
rm -f "$T/n.bvh"
ok_if "an exact name before the part after '|'" ab convert "$G" --clip twist -o "$T/n.bvh"
check "twist is twist, not rig|twist" cmp -s "$T/n.bvh" "$T/names/twist.bvh"
check "twist and rig|twist differ" sh -c "! cmp -s '$T/names/twist.bvh' '$T/names/rig_twist.bvh'"
rm -f "$T/n.bvh"
expect_exit 1 "a short name of two animated clips is an error" ab convert "$G" --clip bend -o "$T/n.bvh"
case "$ERR" in *"clip 'bend' is ambiguous (rig|bend, alt|bend): give the full name"*)
  _ok "the error names both" ;; *) _notok "the error names both" "$ERR" ;; esac
check "an ambiguous clip leaves no file" test ! -e "$T/n.bvh"
expect_exit 1 "an unknown clip" ab convert "$G" --clip nope -o "$T/n.bvh"
case "$ERR" in *"no clip 'nope' (the clips: rig|bend, alt|bend, rig|wave, mesh|wave, twist, rig|twist)"*)
  _ok "the error lists every clip" ;; *) _notok "the error lists every clip" "$ERR" ;; esac
# A model reader's error that says where gives the diagnostic its line.
printf '; FBX 7.4.0 project file\nFBXHeaderExtension:  {\n\tx: "cut\n' > "$T/cut.fbx"
expect_exit 1 "a cut ASCII FBX is bad input" ab info "$T/cut.fbx"
expect_diag "... located at the line the FBX parser names" "$T/cut.fbx:3"
run ab info "$G"
for c in "rig|bend" "mesh|wave" "rig|twist"; do
  n=$(printf '%s\n' "$OUT" | sed -n "s/^  \(.*\): [0-9]* frames at .*/\1/p" | grep -cxF "$c")
  check "info lists '$c' as --clip takes it" test "$n" -eq 1
done

if [ -z "$FBX" ]; then
  skip_test "model clips" "no ../shared/testdata"
  echo "1..$_n"
  exit 0
fi

ok_if "info lists the model's clips" ab info "$FBX"
for want in "joints: 27, skeleton root hip" "clips: 10" \
            "skeleton|kick1: 65 frames at 60 fps (64 ticks at 60 ticks/s" \
            "boxing1: 229 frames at 60 fps" "skeleton|Walktostop: 202 frames"; do
  case "$OUT" in *"$want"*) _ok "info shows '$want'" ;; *) _notok "info shows '$want'" "$OUT" ;; esac
done
if command -v "$PY" > /dev/null 2>&1; then
  ab info --json "$FBX" > "$T/info.json"
  check "info --json has every clip with frames and rate" $PY - "$T/info.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
assert d["joint_count"] == 27 and len(d["joints"]) == 27 and d["joints"][0] == "hip"
c = {x["name"]: x for x in d["clips"]}
assert len(c) == 10
k = c["skeleton|kick1"]
assert k["frames"] == 65 and k["fps"] == 60 and k["ticks"] == 64 and k["ticks_per_second"] == 60
assert abs(k["duration"] - 64 / 60) < 1e-12
PY
  # The JSON holds every field of the text output, the same values.
  for m in "$FBX" "$G"; do
    ab info "$m" > "$T/info.txt"
    ab info --json "$m" > "$T/info.json"
    check "info --json has the skeleton root, units and up axis of the text ($(basename "$m"))" \
      $PY - "$T/info.txt" "$T/info.json" <<'PY'
import json, re, sys
text = open(sys.argv[1]).read()
d = json.load(open(sys.argv[2]))
root = re.search(r"skeleton root (\S+)", text)
assert d["skeleton_root"] == (root and root.group(1)), d.get("skeleton_root")
units = re.search(r"^units: (\S+) m per unit$", text, re.M)
got = d["meters_per_unit"]
assert (got is None) if not units else abs(got - float(units.group(1))) < 1e-8 * got, got
up = re.search(r"^up axis: (\S+)$", text, re.M)
assert d["up_axis"] == (up and up.group(1)), d.get("up_axis")
assert root and units  # both files say them: the check is not vacuous
PY
  done
fi

expect_exit 2 "a model needs --clip" ab convert "$FBX" -o "$T/x.bvh"
expect_exit 2 "BVH-only options are usage errors for models" ab convert "$FBX" --clip boxing1 --order XYZ -o "$T/x.bvh"
expect_exit 2 "--clip all needs a folder" ab convert "$FBX" --clip all -o "$T/x.bvh"
expect_exit 1 "an unknown clip is exit 1" ab convert "$FBX" --clip kick -o "$T/x.bvh"
case "$ERR" in *"no clip 'kick'"*"skeleton|kick1"*) _ok "the error lists the clips" ;; *) _notok "the error lists the clips" "$ERR" ;; esac
check "a failed convert leaves no file" test ! -e "$T/x.bvh"

ok_if "convert one clip with the model's own positions" ab convert "$FBX" --clip "skeleton|kick1" \
  -o "$T/kick.bvh" --positions "$T/kick.model.json"
run ab info "$T/kick.bvh"
case "$OUT" in *"joints: 27 (and 0 End Sites)"*"frames: 65 read, 65 declared"*"(60 fps)"*)
  _ok "the BVH has the model's joints and frames" ;; *) _notok "the BVH has the model's joints and frames" "$OUT" ;; esac
if command -v "$PY" > /dev/null 2>&1 && [ -f "$CMP" ]; then
  ab positions "$T/kick.bvh" --frames all -o "$T/kick.bvh.json" 2>/dev/null
  check "the BVH reads back to the FBX's joint positions (1e-3)" same_positions "$T/kick.model.json" "$T/kick.bvh.json" 1e-3
  check "--positions has the shape of 'positions' (its keys, joints, frame counts, base name)" \
    $PY - "$T/kick.model.json" "$T/kick.bvh.json" <<'PY'
import json, sys
m, b = (json.load(open(p)) for p in sys.argv[1:3])
assert set(b) <= set(m), sorted(set(b) - set(m))
assert set(m) - set(b) == {"clip"} and m["clip"] == "skeleton|kick1", sorted(m)
assert m["tool_version"] == b["tool_version"] and m["frame_time"] == b["frame_time"]
assert m["file"] == "protagonist.fbx" and m["axes"] == "model", (m["file"], m["axes"])
assert m["frames_declared"] == m["frames_loaded"] == b["frames_loaded"] == len(m["frames"]) == 65
assert m["joints"] == b["joints"] and all(list(f) == m["joints"] for f in m["frames"].values())
PY
  ok_if "convert in the file's axes" ab convert "$FBX" --clip boxing1 --file-axes --fps 30 \
    -o "$T/box.bvh" --positions "$T/box.model.json"
  ab positions "$T/box.bvh" --frames all -o "$T/box.bvh.json" 2>/dev/null
  check "file axes at 30 fps read back to the FBX's positions (1e-3)" same_positions "$T/box.model.json" "$T/box.bvh.json" 1e-3
else
  skip_test "positions read back" "no python3 or crosscheck tools"
fi

# A rational rate samples a model clip as it samples a BVH clip: frames at
# k / rate up to the clip's end, none past it (kick1 lasts 64/60 s: 32
# frames at 30000/1001, frames 0..31).
ab convert "$FBX" --clip kick1 -o "$T/kick60.bvh" 2>/dev/null
ab convert "$T/kick60.bvh" --fps 30000/1001 -o "$T/kick_ntsc_b.bvh" 2>/dev/null
ok_if "convert a model clip at 30000/1001" ab convert "$FBX" --clip kick1 --fps 30000/1001 -o "$T/kick_ntsc.bvh"
check "... has the frames of the BVH route (32), none past the clip's end" sh -c "grep -qx 'Frames: 32' '$T/kick_ntsc.bvh' && grep -qx 'Frames: 32' '$T/kick_ntsc_b.bvh'"
ok_if "convert every clip into a folder" ab convert "$FBX" --clip all -o "$T/clips/"
check "ten files" test "$(ls "$T/clips" | wc -l)" -eq 10
for f in boxing1 skeleton_boxing1 skeleton_kick1 protagonist_kick1 skeleton_Walktostop; do
  check "$f.bvh was written" test -s "$T/clips/$f.bvh"
done
check "the files are the same clips" cmp -s "$T/clips/skeleton_kick1.bvh" "$T/kick.bvh"
# A clip converted to BVH plays on the character of its model as the clip
# itself does: the BVH's rest is the model's bind pose, which the
# character's rest skeleton (the thesis keyframes) holds too. (Its OFFSETs
# were the FBX nodes' pose, a frame of motion: played by path= the hands
# were 36 units off.)
THESIS=$AB_SHARED/testdata/thesis/animations/protagonist
if [ -d "$THESIS" ]; then
  rm -rf "$T/ch5" && cp -r "$THESIS" "$T/ch5"
  sed "s|<Bones>|<Bones model=\"$FBX\">|" "$THESIS/bones.cfg" > "$T/ch5/bones.cfg"
  sed 's|</Animation_config>|<Action name="kick" cancelable="false" clip="kick1"/><Action name="kickp" cancelable="false" path="kick.bvh"/></Animation_config>|' \
    "$THESIS/actions.cfg" > "$T/ch5/actions.cfg"
  ab convert "$FBX" --clip kick1 -o "$T/ch5/keyframes/kick.bvh" 2>/dev/null
  run ab config check "$T/ch5"
  case "$ERR" in *"kick.bvh: the OFFSETs"*) _notok "the converted clip's OFFSETs are the character's rest skeleton's" "$ERR" ;;
    *) _ok "the converted clip's OFFSETs are the character's rest skeleton's" ;; esac
  ab play "$T/ch5" --script "kick@0" --duration 2 -o "$T/pk.bvh" -q
  ab play "$T/ch5" --script "kickp@0" --duration 2 -o "$T/pkp.bvh" -q
  expect_exit 0 "... and it plays as the model's clip does (diff --tol 0.01)" ab diff --tol 0.01 "$T/pk.bvh" "$T/pkp.bvh"
else
  skip_test "a converted clip on its character" "no thesis character"
fi
# All clips or none: a target that cannot be written (the fourth clip's
# name is a folder) fails the run before any file is put in place, and a
# file already there is left as it was.
rm -rf "$T/cl2" && mkdir -p "$T/cl2/skeleton_kick1.bvh" && echo old > "$T/cl2/boxing1.bvh"
expect_exit 1 "--clip all with a clip's target a folder is an error" ab convert "$FBX" --clip all -o "$T/cl2/"
check "... writing no clip" test "$(ls -A "$T/cl2" | tr '\n' ' ')" = "boxing1.bvh skeleton_kick1.bvh "
check "... and leaving the existing file as it was" grep -qx old "$T/cl2/boxing1.bvh"
# kick1 is skeleton|kick1: protagonist|kick1 only moves the mesh object.
ok_if "--clip kick1, as anim-bake-formats(5) names it" ab convert "$FBX" --clip kick1 -o "$T/k1.bvh"
check "kick1 is skeleton|kick1" cmp -s "$T/k1.bvh" "$T/kick.bvh"
ok_if "--clip boxing1: the clip of that name" ab convert "$FBX" --clip boxing1 -o "$T/b1.bvh"
check "boxing1 is boxing1, not skeleton|boxing1" cmp -s "$T/b1.bvh" "$T/clips/boxing1.bvh"
check "the two boxing1 clips differ" sh -c "! cmp -s '$T/clips/boxing1.bvh' '$T/clips/skeleton_boxing1.bvh'"

# RobotExpressive.glb: most joints are not animated by a clip and sit where
# their nodes put them. The glTF's own node tree, evaluated by glTF's rules
# (gltf_positions.py), is the reference for both the BVH and --positions;
# its keys are at 24 per second, so frames at 24 fps need no interpolation.
GLB=$(need_shared rigged/RobotExpressive.glb)
if [ -z "$GLB" ]; then
  skip_test "RobotExpressive clips" "no RobotExpressive.glb"
elif ! command -v "$PY" > /dev/null 2>&1 || [ ! -f "$CMP" ]; then
  skip_test "RobotExpressive clips" "no python3 or crosscheck tools"
else
  "$PY" tests/cli/gltf_positions.py "$GLB" Dance 24 "$T/dance.gltf.json"
  ok_if "convert a glTF clip with --positions" ab convert "$GLB" --clip Dance --fps 24 \
    --precision 9 -o "$T/dance.bvh" --positions "$T/dance.model.json"
  ab positions "$T/dance.bvh" --frames all -o "$T/dance.bvh.json" 2>/dev/null
  check "the BVH reads back to the glTF's joint positions (1e-6 of 0.03)" \
    same_positions "$T/dance.gltf.json" "$T/dance.bvh.json" 1e-6
  check "--positions gives the glTF's joint positions (1e-6 of 0.03)" \
    same_positions "$T/dance.gltf.json" "$T/dance.model.json" 1e-6
fi
# A skin bone whose node the file left out (a Maya .x export from
# assimp-testmodels lists a joint3 and a joint4 it has no frame for): the
# model reads, its weights are left out with a warning (the whole file was
# refused).
XTEST=/usr/share/assimp/models/X/anim_test.x
if [ -f "$XTEST" ]; then
  ok_if "a model with a skin bone that has no node reads" ab info "$XTEST"
  case "$ERR" in *"$XTEST: warning: mesh 'pCylinder1' bone 'joint3' matches no node: its weights are left out"*)
    _ok "... and says which bone's weights are left out" ;;
    *) _notok "... and says which bone's weights are left out" "$ERR" ;; esac
  ok_if "... its clip converts" ab convert "$XTEST" --clip cylinder_test -o "$T/xtest.bvh" -q
  ok_if "... and renders on it" ab render "$T/xtest.bvh" --model "$XTEST" --frames 10 --size 32x24 --effects none --png "$T/xtest_%d.png" -q
else
  skip_test "a model with a skin bone that has no node" "assimp-testmodels is not installed"
fi
echo "1..$_n"
