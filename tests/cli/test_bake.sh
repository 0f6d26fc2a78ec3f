#!/bin/sh
# anim-bake bake: the embedded default scene and its assertions (lengths
# relative to the standing height H, see tests/cli/bake_check.py), landings
# from three heights, determinism, streaming memory, --world, the reference
# character and level, and errors.
. tests/cli/lib.sh
CHECK="python3 $AB_ROOT/tests/cli/bake_check.py"
S=$AB_ROOT/testdata/scenes

# bake_checks LABEL REPORT CHECK...: bake_check.py's lines as this script's
# tests, each named after LABEL; bake_check.py failing without saying which
# check failed (a report without a field a check reads) fails too.
bake_checks() {
  label=$1
  shift
  $CHECK "$@" > "$T/bake_checks.txt" 2> "$T/bake_checks.err"; rc=$?
  while read -r line; do
    case "$line" in
      "ok "*) _ok "$label: ${line#ok * - }" ;;
      *) _notok "$label: ${line#not ok * - }" ;;
    esac
  done < "$T/bake_checks.txt"
  if [ "$rc" -ne 0 ] && ! grep -q "^not ok" "$T/bake_checks.txt"; then
    _notok "$label: bake_check.py $*" "exit $rc" "$(cat "$T/bake_checks.err")"
  fi
}

# The default run: writes bake.bvh in the current folder and says so.
(cd "$T" && "$AB_BIN" bake --report "$T/default.jsonl" > "$T/out.txt" 2> "$T/err.txt"); rc=$?
check "default bake exits 0" [ "$rc" -eq 0 ]
check "default bake writes ./bake.bvh" [ -s "$T/bake.bvh" ]
check "default bake says where it wrote" grep -q "bake.bvh" "$T/err.txt"
ok_if "default bake reads back" ab info "$T/bake.bvh"
bake_checks "default scene" "$T/default.jsonl" head ducked touch penetrate feet skirt:-0.9,0.9,-0.4,0.4 runblend smooth landed \
  "limits:$T/bake.bvh:-0.9,0.9,-0.4,0.4"
# The skirt overlaps the legs only where they hold it at a limit. The legs
# moved before each physics step and the skirt met them a step late: a run
# swung a thigh 5 cm a step, past Bullet's 2 cm of contact reach, and 21
# frames had a body 0.009 H into a thigh with every angle well inside its
# limits.
bake_checks "default scene" "$T/default.jsonl" "skirt-gap:0.005:-0.9,0.9,-0.4,0.4"
# The character's limits.cfg holds on every bone in every frame (bake(1)):
# a ducking head kept level went 35 degrees past its cone, a palm laid flat
# on the wall twisted the wrist 52 degrees past its range, and a planted
# foot laid flat went up to 32 degrees past its ankle's (in 353 foot-frames
# of 1186 frames: toe-off with the foot still flat, the duck); it now
# pivots on its ball, the heel lifting.
bake_checks "default scene" "$T/default.jsonl" "joints:$T/bake.bvh:$AB_ROOT/config/default"
# The arms turn no more than 20 degrees a frame (16.5 at most, the left
# reaching for its wall). Not yet the palm turning flat onto the wall (30).
bake_checks "default scene" "$T/default.jsonl" \
  "turns:$T/bake.bvh:20:l_upper_arm,r_upper_arm,l_forearm,r_forearm"
# Nor do the neck and the head as the duck begins: the head's chain had
# only the neck to bend between the chest and the head, and a head 2 cm
# lower took it to its limit in a frame (51 degrees; the head 39). The duck
# now bends the spine by an angle that grows with the duck: 3.3 and 5
# degrees a frame at most.
bake_checks "default scene" "$T/default.jsonl" "turns:$T/bake.bvh:10:neck,head"

# Planted feet hold where they came down, and no joint pops from one frame
# to the next (the worst left is the landing's impact, about 200 H/s^2;
# before feet held and weights eased it was 560 H/s^2: the head's IK
# jumping between solutions, a foot lifting off, a hand reaching out).
# Each step of the cycle covers the body's travel while its foot is down
# (stride: the step time was step_time toward step_time_run whatever the
# stride, and at 3.6 m/s a step's 1.04 m fell 0.2 m short of the body's).
ok_if "default bake in scene space" ab bake -q --world -o "$T/world.bvh" --report "$T/world.jsonl"
ok_if "its positions" ab positions "$T/world.bvh" --frames all -q -o "$T/world.json"
bake_checks "default scene" "$T/world.jsonl" skate:0.05 "pops:$T/world.json:250" stride:0.02
# No planted foot skates, however briefly (skate's mean hides it): the
# edge of the sole that holds moves at most 0.005 H over a plant and 0.002 H
# in a frame. After the landing a planted left foot slid 0.064 H (3.5 cm in
# a frame) as the crouch rose, and at the <Stop/> the forward left foot slid
# 0.097 H back into the stand pose while the right still swung in: the hips
# rose with the pose, out of the held feet's reach. The hips now stay as low
# as a held foot needs (coming down no faster than a toe-off allows), and
# standing, a foot that keeps them lower than the pose would steps into it.
bake_checks "default scene" "$T/world.jsonl" hold:0.005:0.002

# --fps changes the sampling, not the motion: every stage runs on the
# physics step, so a bake at 30 fps is the 60 fps bake's every other frame,
# at 120 fps it has a frame between each two of them, and at 24 fps (2.5
# steps a frame) every other frame falls on a step. At the instants two
# rates share, joints agree within 0.005 H (the tolerance of a planted
# foot on the ground: anything below it is no visible change of pose; only
# the BVH's 6 digits differ, the frames are the same steps) and the
# report's weights within 0.01. With the stages run once per output frame,
# 30 against 60 fps differed by 0.08 H (a skirt bone) and 0.2 (the crouch).
# Between steps the pose is the two steps' blended: the checks of the
# default scene hold at 24 fps too, pops included, but for smooth, which
# bounds the change from one frame to the next (the landing's crouch comes
# in over 0.12 s, three frames at 24 fps: 0.47 a frame). At 120 fps the
# accelerations of linear blends gather on the steps, twice those at 60
# fps: only the motion is compared there.
for fps in 30 24 120; do
  ok_if "--fps $fps bakes in scene space" ab bake -q --world --fps $fps -o "$T/w$fps.bvh" --report "$T/w$fps.jsonl"
  ok_if "... its positions" ab positions "$T/w$fps.bvh" --frames all -q -o "$T/w$fps.json"
  bake_checks "--fps $fps" "$T/w$fps.jsonl" "motion:$T/w$fps.json:$T/world.jsonl:$T/world.json"
done
bake_checks "--fps 24" "$T/w24.jsonl" head ducked touch penetrate feet skirt:-0.9,0.9,-0.4,0.4 runblend landed skate:0.05 "pops:$T/w24.json:250"

# A walk on flat ground: the hips came down 0.026 H in one frame at every
# touch-down (the planted foot's need counted in full at the switch). Its
# planted feet slid at 0.88 H/s (skate measured them across the walk and
# up, and passed: the first frame's targets, at z = 0 over ground at 0,
# looked Z up): its speed, 2.3 H/s, is the reference's walk, and the walk
# cycle covered 0.39 H a step at 2.5 steps a second. The cycle now follows
# the speed (a jog: run factor 0.67, 0.56 H at 4.1 steps a second).
ok_if "a flat walk bakes" ab bake -q "$S/flat_walk.xml" --world -o "$T/flat.bvh" --report "$T/flat.jsonl"
# A walk from standing starts its cycle part way through the left foot's
# swing: the foot's lift came at once as it let go, the ankle 5 cm up and
# the knee 21 degrees in a frame; it now lifts from where it let go.
bake_checks "a flat walk" "$T/flat.jsonl" "turns:$T/flat.bvh:16:l_shin,r_shin"
# A script that ends in <Stop/> ends standing: the bake runs on until both
# feet are down (a second at most). It ended mid-step, a foot 4 cm up.
check "... and ends with both feet down" python3 -c '
import json, sys
last = [json.loads(l) for l in open(sys.argv[1])][-1]
sys.exit(not (last["feet"]["left"]["planted"] and last["feet"]["right"]["planted"]))' "$T/flat.jsonl"
ok_if "its positions" ab positions "$T/flat.bvh" --frames all -q -o "$T/flat.json"
bake_checks "flat walk" "$T/flat.jsonl" feet skate:0.05 hips:0.01 "pops:$T/flat.json:250"
# Its trailing foot rolls onto its ball before it lifts (it lay flat 15
# degrees past the ankle's limit at toe-off, 59 foot-frames), and what the
# foot turns on holds: skate takes the slower of heel and ball.
bake_checks "flat walk" "$T/flat.jsonl" "joints:$T/flat.bvh:$AB_ROOT/config/default" penetrate

# A level walk at 1.2 m/s: the keys roll the foot behind the body onto its
# toes. Held flat there, the leg behind pulled the hips 0.072 H down at
# every step (a 13 cm bob, the walk a crouch); now the planted foot keeps
# the keys' heel lift, turned on its ball, and the hips come down ahead of
# each landing: 0.032 H at most. The stop set the swinging foot down 4 cm
# in a frame (the knee turned 16.7 degrees).
ok_if "a level walk bakes" ab bake -q "$S/level_walk.xml" -o "$T/level.bvh" --report "$T/level.jsonl"
ok_if "its positions" ab positions "$T/level.bvh" --frames all -q -o "$T/level.json"
bake_checks "level walk" "$T/level.jsonl" feet penetrate skate:0.05 hold:0.005:0.002 \
  "turns:$T/level.bvh:12" "pops:$T/level.json:150" "joints:$T/level.bvh:$AB_ROOT/config/default"
check "... the hips within 0.04 H of the stand's, the feet behind on their balls" python3 -c '
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
H, stand = rows[0]["height"], rows[0]["hips_height"]
walk = [r for r in rows if r["cycle_weight"] > 0.99]
rolled = sum(1 for r in walk for s in ("left", "right") if r["feet"][s]["planted"]
             and r["feet"][s]["pivot"] > 0.3 and r["feet"][s]["ground_gap"] < 1e-3 * H)
low = min(r["hips_height"] for r in walk)
sys.exit(not (len(walk) > 100 and stand - low <= 0.04 * H and rolled >= 20))' "$T/level.jsonl"
# Held high, the hips left the foot behind out of reach: it let go under
# the body (no foot planted on a third of the frames, a walk with flight
# phases) and went 0.1-0.3 m back to the pose before it swung forward.
check "... a foot always on the ground, none going back as it lets go" python3 -c '
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
H = rows[0]["height"]
walk = [r for r in rows if r["cycle_weight"] > 0.99]
aloft = sum(1 for r in walk if all(not r["feet"][s]["planted"] and r["feet"][s]["ground_gap"] > 0.003 * H
                                 for s in ("left", "right")))
back = 0.0
for s in ("left", "right"):
    for a, b in zip(walk, walk[1:]):
        if not b["feet"][s]["planted"]:
            back = max(back, a["feet"][s]["target"][2] - b["feet"][s]["target"][2])
sys.exit(not (aloft == 0 and back < 0.005 * H))' "$T/level.jsonl"

# The same walk on ankles that bend little (15 degrees up and 5 down, where
# the default's bend 35 and 50): the planted foot rolls further onto its
# ball (to 47 degrees, where the default's rolls to 21), and the swinging
# foot, whose keys point its toes down further than 5 degrees, turns up on
# its heel; every joint keeps within its limit, the planted feet on the
# ground and where they came down.
mkdir "$T/stiff"
cp "$AB_ROOT/config/default/bones.cfg" "$AB_ROOT/config/default/actions.cfg" "$T/stiff/"
ln -s "$AB_ROOT/config/default/keyframes" "$T/stiff/keyframes"
sed 's/\(alias="[LR]_FOOT" up_dir="0 1 0"\) up="35" down="50"/\1 up="15" down="5"/' \
  "$AB_ROOT/config/default/limits.cfg" > "$T/stiff/limits.cfg"
check "stiff ankles: both narrowed" [ "$(grep -c 'up="15" down="5"' "$T/stiff/limits.cfg")" -eq 2 ]
# (at 4.15 m/s, the reference speed for this character, which a <Walk>
# without speed= took before it took the walk cycle's own)
sed -e 's|<Character |<Character config="stiff" |' -e 's|<Walk to="0 0 12"/>|<Walk to="0 0 12" speed="4.15"/>|' \
  "$S/flat_walk.xml" > "$T/stiff_walk.xml"
check "stiff ankles: the walk at 4.15" grep -q 'speed="4.15"' "$T/stiff_walk.xml"
ok_if "a walk on stiff ankles bakes" ab bake -q "$T/stiff_walk.xml" --world -o "$T/stiff.bvh" \
  --report "$T/stiff.jsonl"
ok_if "its positions" ab positions "$T/stiff.bvh" --frames all -q -o "$T/stiff.json"
bake_checks "stiff ankles" "$T/stiff.jsonl" "joints:$T/stiff.bvh:$T/stiff" feet penetrate skate:0.05 \
  "pops:$T/stiff.json:250"
check "... planted feet turn on their balls, swinging ones on their heels" python3 -c '
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
feet = [r["feet"][s] for r in rows for s in ("left", "right")]
ball = max(f["pivot"] for f in feet if f["planted"])
heel = min(f["pivot"] for f in feet)
sys.exit(not (ball > 0.6 and heel < -0.1))' "$T/stiff.jsonl"

# An action whose spring ease overshoots a joint limit: the wave swings the
# right arm up past its pose (up to 42 degrees a frame in anim-bake play)
# and bends the elbow up to 1.8 degrees the wrong way, past its hinge. The
# solver, given that elbow, bent it the right way by turning the arm a
# quarter turn about itself: 93 degrees in one frame, and back 90 degrees
# seven frames later. The bake now brings the pose within the limits before
# the solve, and no joint turns faster than the action turns it. With the
# spring's default decay (it overshoots 59%, not 21%, 46 degrees a frame in
# play) the upper arm flipped 180 degrees about itself twice.
ok_if "a wave that overshoots bakes" ab bake -q "$S/wave_overshoot.xml" -o "$T/wave.bvh" \
  --report "$T/wave.jsonl"
bake_checks "spring overshoot" "$T/wave.jsonl" "turns:$T/wave.bvh:48" \
  "joints:$T/wave.bvh:$AB_ROOT/config/default"
mkdir "$T/springy"
cp "$AB_ROOT/config/default/bones.cfg" "$AB_ROOT/config/default/limits.cfg" "$T/springy/"
ln -s "$AB_ROOT/config/default/keyframes" "$T/springy/keyframes"
sed 's/ spring_decay="0.25"//' "$AB_ROOT/config/default/actions.cfg" > "$T/springy/actions.cfg"
check "springy wave: the spring's default decay" [ "$(grep -c 'spring_decay' "$T/springy/actions.cfg")" -eq 0 ]
sed 's|<Character |<Character config="springy" |' "$S/wave_overshoot.xml" > "$T/springy_wave.xml"
ok_if "a wave that overshoots further bakes" ab bake -q "$T/springy_wave.xml" -o "$T/springy.bvh" \
  --report "$T/springy.jsonl"
bake_checks "springier overshoot" "$T/springy.jsonl" "turns:$T/springy.bvh:48" \
  "joints:$T/springy.bvh:$T/springy"

# A steady full run (4 m/s, 15.6 frames a step): each foot is on the ground
# through the middle of its step, coming down onto its ground point from
# its swing and lifting off it. A foot was planted only for the last frame
# or two of its contact (a foot planted on 0.10 of the frames: its plant
# eased in over 0.12 s as its 0.15 s on the ground began), hovered 1-5 cm
# over the floor the rest of it, came in along the floor at its swing's
# low lift (0.92 H within 0.02 H of the ground before a plant) and slid
# back to the pose as it let go.
ok_if "a steady run bakes" ab bake -q "$S/steady_run.xml" --world -o "$T/run.bvh" --report "$T/run.jsonl"
ok_if "its positions" ab positions "$T/run.bvh" --frames all -q -o "$T/run.json"
bake_checks "steady run" "$T/run.jsonl" run-planted:0.4 skid:0.02:0.02:0.99 hold:0.005:0.002 feet \
  penetrate "pops:$T/run.json:250" "joints:$T/run.bvh:$AB_ROOT/config/default"

# Under a thin beam the head went 0.03 H into it while head_gap said it
# cleared: the clearance was taken from the neck's ray to a point on top of
# the head, not from the head's own capsule.
ok_if "a walk under a thin beam bakes" ab bake -q "$S/thin_beam.xml" -o "$T/beam.bvh" --report "$T/beam.jsonl"
bake_checks "thin beam" "$T/beam.jsonl" head ducked penetrate duck-rise
# Its duck begins with the neck and the head turning 3.1 and 4.7 degrees a
# frame at most (50 and 38 in a frame when the neck alone bent).
bake_checks "thin beam" "$T/beam.jsonl" "turns:$T/beam.bvh:10:neck,head" "joints:$T/beam.bvh:$AB_ROOT/config/default"
# Under a slab lower than the neck the duck holds all the way through: the
# ceiling rays start at the hips' height (from the neck's, inside the slab,
# they missed it: the duck let go halfway and the head and chest went 0.19
# into it).
ok_if "a walk under a low slab bakes" ab bake -q "$S/low_slab.xml" -o "$T/slab.bvh" --report "$T/slab.jsonl"
bake_checks "low slab" "$T/slab.jsonl" head ducked penetrate duck-rise
# The duck's bend leads the head forward of the pose's: the duck's probes
# look as much further ahead, so the head is down before it gets
# under the slab's edge (it met the edge 0.036 into the slab when they did
# not). The neck and the head turn 5.8 and 8.7 degrees a frame at most
# (44 and 33 in a frame when the neck alone bent).
bake_checks "low slab" "$T/slab.jsonl" "turns:$T/slab.bvh:10:neck,head" "joints:$T/slab.bvh:$AB_ROOT/config/default"
# A hand laid on a close wall bends its elbow away from it: the arm stays on
# the near side while the hand lies there (the elbow was bent out through
# the wall, the upper arm 0.03 H in, for 4.9 s).
ok_if "a walk along a close wall bakes" ab bake -q "$S/close_wall.xml" -o "$T/cw.bvh" --report "$T/cw.jsonl"
bake_checks "close wall" "$T/cw.jsonl" touch touch-clear "turns:$T/cw.bvh:40:l_upper_arm,r_upper_arm,l_hand,r_hand"
# (The walking arm swings the hand into that wall before it is in reach:
# the whole push out of it came in the reach's first frame, the hand 10 cm
# and the upper arm 57 degrees; it now eases in with the reach, 33 degrees
# a frame at most. The palm turns out to the wall, most of a half turn,
# at a bounded rate: eased in over the reach, it turned 51 degrees in a
# frame.)
# A palm turned onto a wall further than the wrist's twist allows stays at
# the end of its range: the solver took the nearer end, and the hand flipped
# 180 degrees in a frame as the twist asked for crossed a half turn. The
# elbow keeps to the swivel nearest its pole that the shoulder allows: it
# swung 35 degrees about the arm in a frame (the upper arm 36.5) where the
# search took a far swivel the limit's quick test allowed over a nearer one.
ok_if "a walk along a diagonal wall bakes" ab bake -q "$S/diagonal_wall.xml" -o "$T/dw.bvh" --report "$T/dw.jsonl"
bake_checks "diagonal wall" "$T/dw.jsonl" touch-any "turns:$T/dw.bvh:60:l_hand,r_hand" \
  "turns:$T/dw.bvh:30:l_upper_arm,r_upper_arm" \
  "joints:$T/dw.bvh:$AB_ROOT/config/default"
# A rig with toes (a toe joint under each foot, without an alias): its
# planted ankles stand as high over the floor as its stand pose holds them
# (the reference's 3% of the height put them 3.5 cm lower, the toes in the
# floor, and the hips came down 5.4 cm standing), the toes ride with the
# foot (they were physics bodies), and the toes' tips, not the toe joint,
# keep off a step's riser (6.9 cm into the floor or the step in all).
python3 "$AB_ROOT/tests/cli/toe_char.py" "$AB_ROOT/config/default" "$T/toes"
sed "s|<Character position=\"0 0 0\" heading=\"0\"/>|<Character config=\"$T/toes\" position=\"0 0 0\" heading=\"0\"/>|" \
  "$S/step_up.xml" > "$T/toes.xml"
ok_if "a rig with toes walks onto a step" ab bake -q "$T/toes.xml" -o "$T/toes.bvh" --report "$T/toes.jsonl"
ok_if "its positions" ab positions "$T/toes.bvh" --frames all -q -o "$T/toes.json"
bake_checks "a rig with toes" "$T/toes.jsonl" feet penetrate
check "... its toes no more than 0.005 H into the floor or the step" python3 -c '
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
H = rows[0]["height"]
worst = 0
for v in json.load(open(sys.argv[2]))["frames"].values():
    for k in ("l_toe", "l_toe.End", "r_toe", "r_toe.End"):
        x, y, z = v[k]
        d = max(0, -y)
        if -1.5 < x < 1.5 and 0 < y < 0.15 and 3 < z < 7:
            d = max(d, min(z - 3, 0.15 - y))
        worst = max(worst, d)
sys.exit(not worst <= 0.005 * H)' "$T/toes.jsonl" "$T/toes.json"
check "... standing, the hips come down less than 0.015 H" python3 -c '
import json, sys
r = json.loads(open(sys.argv[1]).readline())
sys.exit(not r["hips_drop"] < 0.015 * r["height"])' "$T/toes.jsonl"
# Its root on the floor under the hips (as a rig's armature root may
# stand): the ceiling rays started from the root's height, in the floor,
# met it as a ceiling 1.5 H under the head, and the duck folded the
# character upside down under the floor.
python3 "$AB_ROOT/tests/cli/toe_char.py" --floor-root "$AB_ROOT/config/default" "$T/floor_root"
sed "s|<Character position=\"0 0 0\" heading=\"0\"/>|<Character config=\"$T/floor_root\" position=\"0 0 0\" heading=\"0\"/>|" \
  "$S/flat_walk.xml" > "$T/floor_root.xml"
ok_if "a rig rooted on the floor walks" ab bake -q "$T/floor_root.xml" -o "$T/floor_root.bvh" --report "$T/floor_root.jsonl"
bake_checks "a rig rooted on the floor" "$T/floor_root.jsonl" penetrate feet
check "... it never ducks (nothing is over it)" python3 -c '
import json, sys
sys.exit(not max(json.loads(l)["duck"] for l in open(sys.argv[1])) == 0)' "$T/floor_root.jsonl"
# Feet aliases off the leg's chain (L_FOOT on the toe joint, a child of
# the foot, not of the shin): planting is off, and the warning says why
# (it said the aliases were missing).
cp -R "$T/toes" "$T/toes_off"
sed 's|<Bone name="l_foot" alias="L_FOOT"/>|<Bone name="l_toe" alias="L_FOOT"/>|' "$T/toes/bones.cfg" > "$T/toes_off/bones.cfg"
sed "s|$T/toes|$T/toes_off|" "$T/toes.xml" > "$T/toes_off.xml"
ok_if "feet aliases off the leg's chain bake" ab bake "$T/toes_off.xml" -o "$T/toes_off.bvh"
case "$ERR" in *"feet planting is off"*"L_FOOT ('l_toe') is not a child of L_L_LEG ('l_shin')"*) _ok "... and the warning names the joint off the chain" ;;
  *) _notok "... and the warning names the joint off the chain" "$ERR" ;; esac
ok_if "its character check" ab config check "$T/toes"
case "$OUT" in *"dynamic bones (no alias): 8 skirt_"*) _ok "... its toes are not dynamic bones" ;;
  *) _notok "... its toes are not dynamic bones" "$OUT" ;; esac
# Knees its limits keep from bending as the walk needs: the feet miss their
# targets (they ended up to 0.24 under the floor), and the bake says so.
rm -rf "$T/stiffknee" && cp -r "$AB_ROOT/config/default" "$T/stiffknee"
sed 's/alias="\(L\|R\)_L_LEG" axis="1 0 0" min="0" max="150"/alias="\1_L_LEG" axis="1 0 0" min="0" max="30"/' \
  "$AB_ROOT/config/default/limits.cfg" > "$T/stiffknee/limits.cfg"
sed "s|<Character position=\"0 0 0\" heading=\"0\"/>|<Character config=\"$T/stiffknee\" position=\"0 0 0\" heading=\"0\"/>|" \
  "$S/flat_walk.xml" > "$T/stiffknee.xml"
run ab bake "$T/stiffknee.xml" -o "$T/stiffknee.bvh"
case "$RC:$ERR" in 0:*"warning: the left foot misses its target by up to"*"the leg cannot reach it (too far, or kept by the character's joint limits)"*) _ok "feet the knee limits keep from their targets warn" ;;
  *) _notok "feet the knee limits keep from their targets warn" "exit $RC" "$ERR" ;; esac
run ab bake "$S/flat_walk.xml" -o "$T/flat2.bvh"
check "... and feet that reach them do not" sh -c "! printf '%s' \"\$0\" | grep -q 'misses its target'" "$ERR"
# A wall 100 long is touched as a short one is: static boxes are met
# exactly, not by Bullet's single-precision tests (which missed it).
ok_if "a walk along a wall 100 long bakes" ab bake -q "$S/long_wall.xml" -o "$T/lw.bvh" --report "$T/lw.jsonl"
bake_checks "long wall" "$T/lw.jsonl" touch penetrate feet
# A walk the way blocks gives up after 2 s without progress, and says so at
# its step (it was silent: a bake in CI could not tell the character never
# got there); once, though the bake runs its script twice (frames, then
# output).
run ab bake "$S/dead_end.xml" -o "$T/dead.bvh"
case "$RC:$ERR" in 0:"$S/dead_end.xml:"*": warning: this step gave up"*"something blocks the way"*) _ok "a blocked walk warns at its step" ;;
  *) _notok "a blocked walk warns at its step" "exit $RC" "$ERR" ;; esac
check "... once" [ "$(printf '%s\n' "$ERR" | grep -c 'gave up')" -eq 1 ]
# A landing eases into its crouch: the land action, whose own blend-in is
# 0 s, blends in over the smoothing time (it snapped the hips 0.18 down at
# touch-down, 584 H/s^2; the jump's own take-off is about 350).
ok_if "a jump in place bakes" ab bake -q "$S/jump_land.xml" -o "$T/jl.bvh" --report "$T/jl.jsonl"
ab positions "$T/jl.bvh" --frames all -o "$T/jl.json"
bake_checks "a jump in place" "$T/jl.jsonl" landed "pops:$T/jl.json:400"
# Standing, the reference's skirt bodies (which reach past their short bones'
# joints) started 0.027 H inside the thighs, at angles of 0.
bake_checks "a jump in place" "$T/jl.jsonl" skirt-gap:0.005

# A 0.15 step stopped the walk at its riser (the round bottom met the
# corner with a steep normal); the walk now ends on top of it. The foot
# behind on the floor went into the riser (the shin 0.04 H in: dragged
# after the body, then, let go there, snatched up into it as the hips came
# up at once), and the legs jerked at 390 H/s^2.
ok_if "a walk onto a step bakes" ab bake -q "$S/step_up.xml" --world -o "$T/step.bvh" --report "$T/step.jsonl"
check "... and ends on the step" python3 -c '
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
p = rows[-1]["position"]
sys.exit(not (p[2] > 5.5 and abs(p[1] - 0.15) < 0.01))' "$T/step.jsonl"
ok_if "its positions" ab positions "$T/step.bvh" --frames all -q -o "$T/step.json"
bake_checks "a step" "$T/step.jsonl" feet penetrate "pops:$T/step.json:250" hips:0.015 skate:0.05

# Three steps: it climbs them, and its planted feet stand on them (a held
# foot drawn against the next riser stood 0.044 H off its step, its toes
# 0.083 H into the riser). On the stairs and the step above:
#   - penetrate: the toes went 0.03 H into a riser, of a foot dragged after
#     the body and of a swinging one whose ankle was still over the lower
#     step;
#   - pops: the legs jerked at 770 H/s^2 where the ground under a swinging
#     foot jumped by a step's height as the ray under its ankle passed the
#     nose, where a foot let go, and where the capsule stepped up;
#   - hips: the hips dropped 0.035 H (0.038 H on the step) in the tick the
#     capsule stepped up: the body drawn on it rose a step at once, and the
#     foot behind on the lower step pulled the hips down by as much; what
#     is left (0.013 H) is the walk's own late stance (0.007 H a frame on
#     flat ground) and the body's climb, now smooth.
ok_if "a walk up stairs bakes" ab bake -q "$S/stairs.xml" --world -o "$T/stairs.bvh" --report "$T/stairs.jsonl"
ok_if "its positions" ab positions "$T/stairs.bvh" --frames all -q -o "$T/stairs.json"
# Its skirt (the reference's bodies and limits on the embedded character)
# is pushed by the legs on every step: the legs went 0.2 rad past X's limit.
bake_checks "stairs" "$T/stairs.jsonl" feet penetrate "pops:$T/stairs.json:250" hips:0.015 \
  skate:0.05 "limits:$T/stairs.bvh"
# The ankles within their limits going up (10 degrees past them at
# toe-off, 66 foot-frames), and on a step.
bake_checks "stairs" "$T/stairs.jsonl" "joints:$T/stairs.bvh:$AB_ROOT/config/default"
# Stairs whose first riser a step ends just short of: the foot comes down
# from above in front of it, and its toes stay short of the riser (they
# went 0.034 H into the step as it planted).
ok_if "a walk up stairs a step short of the first riser bakes" ab bake -q "$S/stairs_near.xml" -o "$T/sn.bvh" --report "$T/sn.jsonl"
bake_checks "stairs near" "$T/sn.jsonl" penetrate feet skate:0.05 "hold:0.005:0.002"
# Its feet get over the risers without a jump: the planted foot behind,
# left on the floor as the body climbs two steps, lifted at once by all of
# its shin's push off the step (the knee turned 41 degrees in a frame, the
# ankle 0.076 H off its way); the foot coming down in front of the riser
# drew back from it all at once as its sole sank below the step's top.
ok_if "its positions" ab positions "$T/sn.bvh" --frames all -q -o "$T/sn.json"
bake_checks "stairs near" "$T/sn.jsonl" "turns:$T/sn.bvh:25:l_shin,r_shin" \
  "jerk:$T/sn.json:0.03:l_foot,r_foot"
# A 10 cm bar across a walk: the feet get over it without a jump (the knee
# turned 64 degrees in a frame and the ankle's move changed by 0.09 H: the
# body rolled off the bar, the feet let go in its few frames off the
# ground, and the landing snapped the foot back onto its plant; the swing
# did not see the bar between its probes and met it with the toe).
ok_if "a walk over a bar bakes" ab bake -q "$S/bar_walk.xml" -o "$T/bar.bvh" --report "$T/bar.jsonl"
ok_if "its positions" ab positions "$T/bar.bvh" --frames all -q -o "$T/bar.json"
bake_checks "bar" "$T/bar.jsonl" penetrate feet skate:0.05 "hold:0.005:0.002" \
  "turns:$T/bar.bvh:25:l_shin,r_shin" "jerk:$T/bar.json:0.06:l_foot,r_foot"
# Turning on the spot, and as a walk stops: the feet step round with the
# body. Held with it, a planted foot swivelled round its heel as the body
# turned, the whole figure like a statue on a turntable (the toes swept
# 12-25 cm along the floor, the feet turned by up to 112 degrees while
# planted); now each planted foot keeps its heading (within 5 degrees),
# its toes out of the floor, its ankle within its limit.
ok_if "turns on the spot bake" ab bake -q "$S/turn_in_place.xml" -o "$T/turn.bvh" --report "$T/turn.jsonl"
ok_if "their positions" ab positions "$T/turn.bvh" --frames all -q -o "$T/turn.json"
bake_checks "turns on the spot" "$T/turn.jsonl" "hold:0.005:0.002:5" feet penetrate skate:0.05 \
  "pops:$T/turn.json:250" "joints:$T/turn.bvh:$AB_ROOT/config/default"
bake_checks "a step" "$T/step.jsonl" "joints:$T/step.bvh:$AB_ROOT/config/default"
check "... and ends on the landing" python3 -c '
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
sys.exit(not abs(rows[-1]["position"][1] - 0.6) < 0.01)' "$T/stairs.jsonl"

# One scene in metres, centimetres and kilometres (unit and the
# character's scale set so that it is the same 1.825 m character in the
# same world) bakes the same motion: the BVH is in the character's own
# units, so the files agree (to 1e-5, printed to 1e-6). In centimetres the
# capsule stopped in front of the 0.15 m step and the Walks gave up (126
# frames more, 2.8 m apart): the physics ran in scene units, where Bullet's
# absolute tolerances (its margins rounding the step's edge by 0.1 mm
# instead of 1 cm) meant another world; the skirt's springs met moments of
# inertia 1e4 times larger. In kilometres its boxes were too small for the
# physics.
for u in m cm km; do
  ok_if "a scene in $u bakes" ab bake -q "$S/units_$u.xml" -o "$T/units_$u.bvh" --report "$T/units_$u.jsonl"
done
check "... and climbs the step in every unit" python3 -c '
import json, sys
for path, per_metre in zip(sys.argv[1:], (1, 100, 0.001)):
    rows = [json.loads(l) for l in open(path)]
    p = [v / per_metre for v in rows[-1]["position"]]
    if not (rows[-1]["script_step"] == -1 and p[2] > 7.5 and abs(p[1] - 0.15) < 0.01):
        sys.exit("%s ends at %s" % (path, p))' "$T/units_m.jsonl" "$T/units_cm.jsonl" "$T/units_km.jsonl"
# A hand in contact with a wall has its gap to it from the first frame of
# the reach (it was -1, none, until the hand came within 0.05 H).
check "a hand in contact has a gap" python3 -c '
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
sys.exit(any(r["hands"][k]["contact"] and r["hands"][k]["gap"] == -1 for r in rows for k in ("left", "right")))' "$T/units_m.jsonl"
ok_if "centimetres bake what metres bake" ab diff "$T/units_m.bvh" "$T/units_cm.bvh" --tol 1e-5
ok_if "kilometres bake what metres bake" ab diff "$T/units_m.bvh" "$T/units_km.bvh" --tol 1e-5

# Every joint is written, dynamic bones included.
check "the BVH holds the skirt" grep -q "JOINT skirt_front" "$T/bake.bvh"

# Same scene, same bytes.
ok_if "second run" ab bake -q -o "$T/again.bvh"
check "two runs give byte-identical BVH" cmp -s "$T/bake.bvh" "$T/again.bvh"

# A Walk or Run without speed= and no <Locomotion> takes the reference
# speeds scaled to the character: it gets there (it used to stand still).
for step in Walk Run; do
  printf '<Scene>\n  <Character/>\n  <Static><Plane normal="0 1 0"/></Static>\n  <Script><%s to="0 0 2"/></Script>\n</Scene>\n' "$step" > "$T/nospeed_$step.xml"
  ok_if "a $step without speed= bakes" ab bake -q "$T/nospeed_$step.xml" -o "$T/nospeed_$step.bvh" --report "$T/nospeed_$step.jsonl"
  check "... and arrives" python3 -c '
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
z = rows[-1]["position"][2]
assert abs(z - 2) < 0.1, z
assert max(r["speed"] for r in rows) > 0.5, "never moved"
' "$T/nospeed_$step.jsonl"
done

# A walk a wall blocks gives up, and the script goes on: the count of
# frames the BVH announces is the frames it holds (the count used to run
# without the skirt's bodies, which the walker meets, and came out short).
cat > "$T/blocked.xml" <<'EOF'
<Scene step_rate="60">
  <Character position="0 0 0"/>
  <Static>
    <Plane name="ground" normal="0 1 0"/>
    <Box name="wall" position="0 1.5 2" size="6 3 0.2"/>
  </Static>
  <Script><Walk to="0 0 5" speed="1.2"/><Stop/></Script>
</Scene>
EOF
ok_if "a walk blocked by a wall, then Stop" ab bake -q "$T/blocked.xml" -o "$T/blocked.bvh"
run ab info "$T/blocked.bvh"
check "... its BVH reads back" [ "$RC" -eq 0 ]

# A walk off a 0.9 m ledge that stops soon after the landing, jumps on the
# spot and stands: the feet hold through the crouch and the stop (the foot
# behind slid 0.028 H in a frame as the crouch rose, 0.08 H over one plant
# after the jump) and step into the stand pose, which the hips end in.
ok_if "a landing, a stop and a jump bake" ab bake -q "$S/land_stop.xml" --world -o "$T/land.bvh" \
  --report "$T/land.jsonl"
bake_checks "a landing and a stop" "$T/land.jsonl" landed feet penetrate hold:0.005:0.002 skate:0.05
# In the landing's crouch the thighs came up through the front of the skirt:
# held at its limit, a strip met them with sideways contact normals, and its
# spring swung it back down through them (0.023 H in, inside its limits).
bake_checks "a landing and a stop" "$T/land.jsonl" skirt-gap:0.005 "limits:$T/land.bvh"
check "... standing, the hips as at the start" python3 -c '
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
sys.exit(not abs(rows[-1]["hips_drop"] - rows[0]["hips_drop"]) <= 0.002 * rows[0]["height"])' "$T/land.jsonl"

# Landing crouch depth grows with the height of the fall.
for h in 03 06 10; do
  ok_if "drop $h bakes" ab bake -q "$S/drop_$h.xml" -o "$T/drop$h.bvh" --report "$T/drop$h.jsonl"
done
depth() {
  python3 -c '
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
stand = rows[0]["hips_height"]
after = [r["hips_height"] for r in rows if r["crouch"] > 0]
print("%.6f" % (stand - min(after) if after else 0))' "$1"
}
d1=$(depth "$T/drop03.jsonl"); d2=$(depth "$T/drop06.jsonl"); d3=$(depth "$T/drop10.jsonl")
check "crouch depth grows with the fall ($d1 < $d2 < $d3)" \
  python3 -c "import sys; a, b, c = map(float, sys.argv[1:]); sys.exit(not (0 < a < b < c))" "$d1" "$d2" "$d3"

# --world: scene axes and units; the same positions as the character-space file with C applied
# (for the default character C is the identity, so the files agree joint for joint).
ok_if "--world bakes" ab bake -q --world -o "$T/world.bvh"
ok_if "--world matches the character-space bake" ab diff "$T/bake.bvh" "$T/world.bvh" --tol 1e-5

# Output to standard output, the rate option.
ab bake -q -o - > "$T/stdout.bvh" 2> "$T/stdout.err"
check "-o - writes BVH to standard output" cmp -s "$T/stdout.bvh" "$T/bake.bvh"
# A step ends on the frame where the next begins, and that frame's report
# names the next step; the last frame is the script's end. Two Waits of 1 s
# and 0.5 s at 60 frames a second: step 1 from frame 60 (it was 61, the tick
# after, so a <Play> after the first Wait started on a frame that still
# named the Wait), and 91 frames, the last at 1.5 s (there were 92).
printf '%s\n' '<Scene><Character/><Static><Plane/></Static>' \
  '<Script><Wait seconds="1"/><Wait seconds="0.5"/></Script></Scene>' > "$T/waits.xml"
ok_if "two Waits bake" ab bake -q "$T/waits.xml" -o "$T/waits.bvh" --report "$T/waits.jsonl"
check "... the second Wait's first frame names it, the last frame is the end" python3 -c '
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
steps = [r["script_step"] for r in rows]
sys.exit(not (steps.index(1) == 60 and len(rows) == 91 and abs(rows[-1]["time"] - 1.5) < 1e-9
              and steps[-1] == -1 and steps[-2] == 1))' "$T/waits.jsonl"

# A scene's error at its first byte is not taken for a model given as BVH
# (the convert hint followed "the scene has no <Character>").
printf '%s\n' '<Scene><Static><Plane/></Static></Scene>' > "$T/nochar.xml"
ab bake -q "$T/nochar.xml" -o "$T/nochar.bvh" 2> "$T/nochar.err"
check "a scene without a character: a located error and no model hint" sh -c '
grep -q "nochar.xml:1:1: error: the scene has no <Character>" "$1" && ! grep -q "model file" "$1"' _ "$T/nochar.err"

# A <Walk> and a <Run> without speed= move at the cycles' own speeds: the
# reference's speeds scaled to the embedded character made the walk 4.15
# m/s (a run) and the run 11.4 m/s, the feet 0.33 off their targets.
printf '%s\n' '<Scene><Character/><Static><Plane/></Static>' \
  '<Script><Walk to="0 0 8"/><Run to="0 0 30"/><Stop/></Script></Scene>' > "$T/defspeed.xml"
ok_if "a walk and a run without speeds bake" ab bake -q "$T/defspeed.xml" -o "$T/defspeed.bvh" --report "$T/defspeed.jsonl"
check "... at the cycles' own speeds" python3 -c '
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
walk = max(r["speed"] for r in rows if r["script_step"] == 0)
run = max(r["speed"] for r in rows if r["script_step"] == 1)
sys.exit(not (1.0 < walk < 2.5 and 3.0 < run < 6.0))' "$T/defspeed.jsonl"

ok_if "--fps 30 bakes" ab bake -q --fps 30 -o "$T/b30.bvh"
check "--fps 30 writes frame time 1/30" grep -q "Frame Time: 0.0333333" "$T/b30.bvh"

# Memory does not grow with the script: a 1-minute and a 10-minute walk.
rss() { /usr/bin/time -f "%M" "$AB_BIN" bake -q "$1" -o "$T/long.bvh" 2>&1 >/dev/null | tail -1; }
if [ -x /usr/bin/time ]; then
  sh "$S/long.sh" 1 > "$T/long1.xml"; sh "$S/long.sh" 10 > "$T/long10.xml"
  m1=$(rss "$T/long1.xml"); m10=$(rss "$T/long10.xml")
  check "10-minute script peak RSS ($m10 KiB) within 20% of 1-minute ($m1 KiB)" \
    [ "$m10" -le $((m1 + m1 / 5)) ]
  f10=$(awk '$1 == "Frames:" { print $2; exit }' "$T/long.bvh")
  check "the 10-minute script baked $f10 frames" [ "${f10:-0}" -ge 36000 ]
else
  skip_test "memory independent of the script length" "/usr/bin/time is not installed"
fi

# Usage errors: exit 2.
expect_exit 2 "unknown option" ab bake --frobnicate
expect_exit 2 "bad --fps" ab bake --fps 0
expect_exit 2 "bad --precision" ab bake --precision 99
expect_exit 2 "two scenes" ab bake a.xml b.xml
expect_exit 0 "--help" ab bake --help

# Bad scenes: exit 1, every error reported at its place (and no other), and
# no output written.
bad() { # NAME FILE LOC...: LOC relative to the scene's folder
  what=$1 file=$2
  shift 2
  rm -f "$T/bad.bvh" "$T/bad.jsonl"
  expect_exit 1 "$what exits 1" ab bake "$S/bad/$file" -o "$T/bad.bvh" --report "$T/bad.jsonl"
  for loc in "$@"; do
    expect_diag "$what is located at $loc" "$S/bad/$loc"
  done
  check "$what reports $# error(s)" [ "$(printf '%s\n' "$ERR" | grep -c ': error: ')" -eq $# ]
  check "$what writes nothing" sh -c "[ ! -e '$T/bad.bvh' ] && [ ! -e '$T/bad.jsonl' ] && ! ls '$T' | grep -q '^bad\.'"
}
bad "unknown element" unknown_elem.xml unknown_elem.xml:4:3
bad "a skirt past the physics' ranges" skirt_range.xml skirt_range.xml:10:12 skirt_range.xml:10:28
bad "lengths past the physics' range" length_range.xml length_range.xml:10:12 length_range.xml:11:12 \
  length_range.xml:12:11
# A scene that reads (render draws it) but whose bake leaves the physics'
# range: the error is at the step that was running, and says when.
rm -f "$T/runaway.bvh"
expect_exit 1 "a jump that rises past the physics' range" ab bake "$S/runaway_jump.xml" -o "$T/runaway.bvh"
expect_diag "... is located at its step" "$S/runaway_jump.xml:10:5"
check "... says when and that the character went past it" \
  sh -c "printf '%s\n' \"\$1\" | grep -q 'step 2 of 3 of the script, 1.22 s in: the character went past what the physics holds'" _ "$ERR"
check "... writing nothing" test ! -e "$T/runaway.bvh"
bad "bad vector" bad_vector.xml bad_vector.xml:2:13
bad "no character" no_character.xml no_character.xml:1:1
bad "negative time" bad_number.xml bad_number.xml:4:9
bad "unknown action" unknown_action.xml unknown_action.xml:4:3
bad "malformed XML" malformed.xml malformed.xml:4:3
bad "missing mesh" missing_mesh.xml missing_mesh.xml:4:9
bad "zero-size box" zero_box.xml zero_box.xml:4:25
# What the physics cannot hold is the scene's error at its attribute (it
# was the physics' own message, "box half_extents.z must be in ...", with
# no location).
# A character that starts inside an object is the scene's error at its
# position (it walked inside the box, then popped out 1 m in one frame); the
# scene reads (render draws it), the bake does not start.
rm -f "$T/inside.bvh"
expect_exit 1 "a character inside a box at the start" ab bake "$S/start_inside.xml" -o "$T/inside.bvh"
expect_diag "... is an error at its position" "$S/start_inside.xml:4:13"
check "... writing nothing" test ! -e "$T/inside.bvh"
# A feature or a script given twice is a slip, not a setting the last one
# wins (or scripts joined).
bad "a feature and a script given twice" twice.xml twice.xml:4:12 twice.xml:6:2
bad "sizes and positions past the physics' range" physics_range.xml physics_range.xml:2:13 \
  physics_range.xml:4:25 physics_range.xml:5:8
# The physics' range is in metres: in centimetres a box 0.001 across is
# too small, a position 5e7 from the origin within it (it was the other way
# round).
bad "the physics' range in centimetres" physics_range_cm.xml physics_range_cm.xml:2:13 \
  physics_range_cm.xml:4:25 physics_range_cm.xml:6:8
# A character too small for the physics is an error at its scale (it was
# the physics' own message, "capsule radius must be in ...", with no
# location); the scene reads (render draws it), the bake does not start.
rm -f "$T/tiny.bvh"
expect_exit 1 "a character too small for the physics" ab bake "$S/tiny_character.xml" -o "$T/tiny.bvh"
expect_diag "... is an error at its scale" "$S/tiny_character.xml:6:31"
# A character far from a person's size (a rig in centimetres in a scene in
# metres: a 100-fold giant) bakes, with a warning at its scale.
sed 's|scale="0.001"|scale="100"|' "$S/tiny_character.xml" > "$T/giant.xml"
ok_if "a 180 m character bakes" ab bake "$T/giant.xml" -o "$T/giant.bvh"
case "$ERR" in *"$T/giant.xml:6:31: warning: the character stands 182.5 m tall"*"scale="*) _ok "... with a warning at its scale" ;;
  *) _notok "... with a warning at its scale" "$ERR" ;; esac
check "... writing nothing" test ! -e "$T/tiny.bvh"
# Errors that do not depend on each other are all reported: a bad attribute
# in <Static> and a bad script step; two unknown actions and a bad box.
bad "two errors" two_errors.xml two_errors.xml:5:38 two_errors.xml:8:9
bad "unknown actions" unknown_actions.xml unknown_actions.xml:5:25 unknown_actions.xml:8:3 unknown_actions.xml:10:3
# The character's errors in every file of its folder, with the scene's own.
C=../../config/chars/many_files
bad "a bad scene's bad character" character_errors.xml character_errors.xml:6:10 \
  $C/bones.cfg:2:32 $C/bones.cfg:3:8 $C/actions.cfg:3:23 $C/actions.cfg:8:13 \
  $C/../../good/keyframes/broken.bvh:12:20
# limits.cfg is a file of the folder: its errors come with the others of
# the folder, even when the character does not load (they were reported
# only once it had loaded, after the scene's <Play> steps were checked
# against it and its model was measured).
L=../../config/limits
bad "a bad limits.cfg of a character that does not load" limits_errors.xml \
  $L/bones_error/bones.cfg:5:34 $L/bones_error/limits.cfg:7:36
bad "a bad limits.cfg and a <Play> it lacks" limits_and_play.xml \
  $L/broken/limits.cfg:3:22 $L/broken/limits.cfg:4:2 $L/broken/limits.cfg:5:30 \
  limits_and_play.xml:9:3
check "... the folder's errors before the scene's that depend on it" sh -c '
printf "%s\n" "$1" | grep ": error: " | tail -n 1 | grep -q "limits_and_play.xml:9:3: error:"' - "$ERR"
# A <Character> with an error names no character: its folder is not checked,
# and the scene is not said to lack one.
bad "an error in <Character>" character_element_error.xml character_element_error.xml:4:52
# A missing character folder or model is the scene's error, at the attribute.
bad "missing character folder" missing_config.xml missing_config.xml:3:13
case "$ERR" in *"error: character folder $S/bad/no/such/character: no such directory"*) _ok "... named" ;;
  *) _notok "... named" "$ERR" ;; esac
bad "missing model" missing_model.xml missing_model.xml:4:13
case "$ERR" in *"error: model $S/bad/no/such/model.fbx: cannot open"*) _ok "... named" ;; *) _notok "... named" "$ERR" ;; esac
bad "missing model of a character folder" missing_model_of_character.xml missing_model_of_character.xml:3:40
echo "previous" > "$T/keep.bvh"
run ab bake "$S/bad/bad_vector.xml" -o "$T/keep.bvh"
check "a failed bake leaves an existing file alone" grep -qx previous "$T/keep.bvh"
expect_exit 1 "missing scene file" ab bake "$T/nope.xml" -o "$T/bad.bvh"

# The reference character (protagonist.fbx with its BVH poses and actions.cfg)
# in the reference level at the reference placement. What differs from the
# reference engine and why:
#   - all poses map onto the model's skeleton (the engine mixed BVH and FBX
#     offsets, so bone lengths changed while blending);
#   - the controller steps up kerbs of 0.12 H; the engine's character could
#     not step onto the obstacle's platform, so the walk starts on it;
#   - IK stops on tolerance (1e-3 character units) with a cap of 16, not at
#     10 iterations and 0.005 / 0.1 units;
#   - the skirt's gap to the legs is not asserted here: the model's skirt
#     bones hug the thighs, so the reference's skirt bodies (capsules r 0.15,
#     h 0.6) start inside the legs; the legs push them to their limits (and
#     went 0.85 rad past them before the limits were held after each step);
#   - penetration is not asserted here either: the pose files put the hips
#     about 0.5 units higher than the model's legs reach, so planting the feet
#     lowers the hips that far, and walking in a deep duck under the roof the
#     knees brush the platform (the shins' capsules reach 0.02 H into it).
if [ -n "$(need_shared thesis/models/protagonist.fbx)" ]; then
  ok_if "reference scene bakes" ab bake -q "$S/thesis.xml" -o "$T/thesis.bvh" --report "$T/thesis.jsonl"
  bake_checks "reference scene" "$T/thesis.jsonl" head ducked feet smooth "limits:$T/thesis.bvh"
  # Ducking deep under a beam, the thighs come up under the front of the
  # skirt: fSkirt went 0.63 rad past X's limit (1.13 rad), 65 degrees from
  # its first frame in the BVH where the limits allow 29.
  ok_if "a deep duck under a beam bakes" ab bake -q "$S/skirt_swing.xml" -o "$T/swing.bvh" --report "$T/swing.jsonl"
  bake_checks "a deep duck under a beam" "$T/swing.jsonl" head ducked "limits:$T/swing.bvh"
  # Its walk ends with the left foot planted at the step's far edge, where
  # the ray under it met the box's rounded edge: the foot tilted 32 degrees
  # onto its toes stood 0.08 H off the step.
  bake_checks "a deep duck under a beam" "$T/swing.jsonl" feet
  check "reference BVH holds the 8 skirt bones" [ "$(grep -c 'JOINT .*Skirt' "$T/thesis.bvh")" -eq 8 ]
  # Its feet hold and nothing pops (the walk starts and stops; 490 H/s^2
  # before, at the first steps).
  ok_if "reference scene in scene space" ab bake -q --world "$S/thesis.xml" -o "$T/thesis_w.bvh" --report "$T/thesis_w.jsonl"
  ok_if "its positions" ab positions "$T/thesis_w.bvh" --frames all -q -o "$T/thesis_w.json"
  bake_checks "reference scene" "$T/thesis_w.jsonl" skate:0.05 "pops:$T/thesis_w.json:200"
  # The second part: past the polls, on the floor (penetration holds here).
  # Running at a beam 0.5 deep: the duck's probes ahead used to be a third
  # of the look-ahead apart (0.9 units at a run), so the beam slipped between
  # them, the duck let go just before it and snapped back under it.
  ok_if "a run under a beam bakes" ab bake -q "$S/duck_run.xml" -o "$T/duck_run.bvh" --report "$T/duck_run.jsonl"
  bake_checks "a run under a beam" "$T/duck_run.jsonl" head ducked duck-rise
  ok_if "reference walls scene bakes" ab bake -q --world "$S/thesis_walls.xml" -o "$T/walls.bvh" --report "$T/walls.jsonl"
  ok_if "its positions" ab positions "$T/walls.bvh" --frames all -q -o "$T/walls.json"
  # Its feet slid at 0.45 H/s (0.08 once the cycle followed the speed: the
  # legs cycled on through the turn in place, and the walk set off with its
  # planted foot a step behind where the cycle put it).
  # A planted foot there slid 0.075 H at the walk's stop.
  bake_checks "reference walls" "$T/walls.jsonl" penetrate touch-any skate:0.05 hold:0.005:0.002
  check "... no hand jerks: largest hand acceleration under 150 H/s^2" python3 -c '
import json, math, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
pos = json.load(open(sys.argv[2]))
H, dt = rows[0]["height"], pos["frame_time"]
f = [pos["frames"][k] for k in sorted(pos["frames"], key=int)]
worst = max(math.dist([2 * b - a - c for a, b, c in zip(f[i - 1][j], f[i][j], f[i + 1][j])], [0, 0, 0])
            for i in range(1, len(f) - 1) for j in ("lHand", "rHand", "lForeArm", "rForeArm")) / dt / dt
sys.exit(not worst <= 150 * H)' "$T/walls.jsonl" "$T/walls.json"
  # Its planted feet slid after the body at 0.74 H/s: the walk cycle
  # covered 1.5 units a step at 2.5 steps a second where the body went up
  # to 9 units a second, and a held foot soon fell out of the leg's reach.
  # The cycle now follows the speed (run factor and step rate from the
  # walk's and the run's strides), and a running foot behind the body
  # takes off rather than pull the hips down: the swinging leg that went
  # out of reach at frame 99 and jerked back (287 H/s^2) is gone with it.
  ok_if "reference polls scene bakes" ab bake -q --world "$S/thesis_polls.xml" -o "$T/polls.bvh" --report "$T/polls.jsonl"
  ok_if "its positions" ab positions "$T/polls.bvh" --frames all -q -o "$T/polls.json"
  bake_checks "reference polls" "$T/polls.jsonl" penetrate feet smooth skate:0.05 "pops:$T/polls.json:250" \
    stride:0.02
  check "the polls walk passes them" python3 -c '
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
sys.exit(not (rows[0]["position"][0] < 20 and rows[-1]["position"][0] > 36))' "$T/polls.jsonl"
  # A clip action is played where the character stands. The model's kick1
  # starts 60 units ahead of the character with both feet 14 units up:
  # the standing foot was held where it stood while the body slid on over
  # the blend in, and held on the ground it pulled the hips down the
  # whole 0.2 H they may go; the kicking knee flipped 90 degrees in a
  # frame (the clip itself turns it 28 at most).
  K=$T/kickchar
  cp -R "$(need_shared thesis/animations/protagonist)" "$K"
  sed "s|<Bones>|<Bones model=\"$(need_shared thesis/models/protagonist.fbx)\">|" \
    "$(need_shared thesis/animations/protagonist/bones.cfg)" > "$K/bones.cfg"
  sed 's|</Animation_config>|<Action name="kick" cancelable="false" interpolation_duration="0.2" clip="kick1"/><Action name="wstop" cancelable="false" interpolation_duration="0.2" clip="skeleton\|Walktostop"/></Animation_config>|' \
    "$(need_shared thesis/animations/protagonist/actions.cfg)" > "$K/actions.cfg"
  cat > "$T/kick.xml" <<EOF
<Scene><Character config="$K" up="z" scale="0.05"/><Static><Plane/></Static>
<Script><Wait seconds="0.5"/><Play action="kick"/><Wait seconds="0.5"/></Script></Scene>
EOF
  ok_if "a model clip's kick bakes" ab bake -q "$T/kick.xml" -o "$T/kick.bvh" --report "$T/kick.jsonl"
  # Its knees bend as the clip bends them where the feet are not held (a
  # thigh turned 46 degrees in a frame with the bend toward the heading).
  bake_checks "a kick" "$T/kick.jsonl" feet hips:0.02 "turns:$T/kick.bvh:65:rShin,lShin" \
    "turns:$T/kick.bvh:35:rThigh,rFoot,lThigh,lFoot"
  check "... the hips come down at most 0.05 H" python3 -c '
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
sys.exit(not max(r["hips_drop"] for r in rows) <= 0.05 * rows[0]["height"])' "$T/kick.jsonl"
  # The reference's slow walk (0.6 m/s): its keys lift the foot behind the
  # body 21 cm. Held flat, it pulled the hips 0.09 H down at every step;
  # on its ball with the hips held high, it let go late and went 0.05 H
  # back to the pose as it unrolled. The same three figures as the level
  # walk's.
  printf '<Scene><Character config="%s" up="z" scale="0.0275"/><Static><Plane/></Static><Script><Walk to="0 0 10" speed="0.6"/><Stop/></Script></Scene>\n' \
    "$(need_shared thesis/animations/protagonist)" > "$T/pslow.xml"
  ok_if "the reference's slow walk bakes" ab bake -q "$T/pslow.xml" -o "$T/pslow.bvh" --report "$T/pslow.jsonl"
  bake_checks "the reference's slow walk" "$T/pslow.jsonl" feet hold:0.005:0.002 "turns:$T/pslow.bvh:15"
  check "... the hips within 0.04 H, a foot always down, none going back" python3 -c '
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
H, stand = rows[0]["height"], rows[0]["hips_height"]
walk = [r for r in rows if r["cycle_weight"] > 0.99]
aloft = sum(1 for r in walk if all(not r["feet"][s]["planted"] and r["feet"][s]["ground_gap"] > 0.003 * H
                                 for s in ("left", "right")))
back = max(a["feet"][s]["target"][2] - b["feet"][s]["target"][2]
           for s in ("left", "right") for a, b in zip(walk, walk[1:]) if not b["feet"][s]["planted"])
low = min(r["hips_height"] for r in walk)
sys.exit(not (len(walk) > 300 and stand - low <= 0.04 * H and aloft == 0 and back < 0.005 * H))' "$T/pslow.jsonl"
  # A scene's model= that the folder's aliases do not fit: the folder's
  # errors each name the attribute that swapped the model.
  ROBOT=$(need_shared rigged/RobotExpressive.glb)
  printf '<Scene><Character config="%s" model="%s" up="z"/><Static><Plane/></Static><Script><Wait seconds="0.2"/></Script></Scene>\n' \
    "$(need_shared thesis/animations/protagonist)" "$ROBOT" > "$T/swap.xml"
  rm -f "$T/swap.bvh"
  expect_exit 1 "a scene's model that the folder's aliases do not fit" ab bake "$T/swap.xml" -o "$T/swap.bvh"
  check "... every error names the scene's model=" sh -c '
n=$(printf "%s\n" "$1" | grep -c ": error: "); w=$(printf "%s\n" "$1" | grep -c "loading the folder with the model named at $2:1:")
[ "$n" -gt 0 ] && [ "$n" -eq "$w" ]' _ "$ERR" "$T/swap.xml"
  check "... writing nothing" test ! -e "$T/swap.bvh"
  # A clip that travels (a walk to a stop) carries the character along: the
  # body slid back to its capsule as the clip ended, 1.6 m in 0.2 s with
  # both feet in the air.
  cat > "$T/wstop.xml" <<EOF
<Scene><Character config="$K" up="z" scale="0.05"/><Static><Plane/></Static>
<Script><Wait seconds="0.3"/><Play action="wstop"/><Wait seconds="0.5"/></Script></Scene>
EOF
  ok_if "a model clip's walk to a stop bakes" ab bake -q --world "$T/wstop.xml" -o "$T/wstop.bvh" --report "$T/wstop.jsonl"
  ok_if "its positions" ab positions "$T/wstop.bvh" --frames all -q -o "$T/wstop.json"
  check "... the character ends where the walk took it, the hips never 0.05 H in a frame" python3 -c '
import json, math, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
H = rows[0]["height"]
f = json.load(open(sys.argv[2]))["frames"]
hip = [f[k]["hip"] for k in sorted(f, key=int)]
went = math.dist(rows[-1]["position"], rows[0]["position"])
step = max(math.dist(a, b) for a, b in zip(hip, hip[1:]))
end = rows[-1]["position"]
sys.exit(not (went > 0.5 * H and step < 0.05 * H and math.hypot(hip[-1][0] - end[0], hip[-1][2] - end[2]) < 0.1 * H))' \
    "$T/wstop.jsonl" "$T/wstop.json"
else
  skip_test "reference scene" "../shared/testdata is not there"
fi

# Two corners and a reversal (see the scene): no joint turns more than 20
# degrees in a frame, a planted foot holds its target, no foot jumps.
ok_if "a walk round corners and back bakes" ab bake -q "$S/corners_walk.xml" -o "$T/corners.bvh" \
  --report "$T/corners.jsonl"
ok_if "its positions" ab positions "$T/corners.bvh" --frames all -q -o "$T/corners.json"
bake_checks "corners" "$T/corners.jsonl" feet penetrate skate:0.05 "turns:$T/corners.bvh:20" \
  "jerk:$T/corners.json:0.06:l_foot,r_foot" "pops:$T/corners.json:150"

# A model in an A-pose (RiggedFigure: its arms slope 30 degrees down at
# rest) reaching for a wall beside its walk: its palm, taken straight down
# from the rest pose rather than square to the sloping hand, was laid 30
# degrees off the wall's face, and the fingers held the hand 0.125 m off it
# while the report said contact at full weight.
RIG=$(need_shared rigged/RiggedFigure/RiggedFigure.gltf)
if [ -n "$RIG" ]; then
  mkdir "$T/rfig"
  ok_if "an A-pose model's clip converts" ab convert "$RIG" --clip clip0 -o "$T/rfig/clip0.bvh" -q
  ok_if "... its first frame is the stand pose" ab convert "$T/rfig/clip0.bvh" --frames 0:1 -o "$T/rfig/stand.bvh" -q
  {
    echo "<Bones model=\"$RIG\">"
    for a in HIP:2 ABDOMEN:11 CHEST:12 NECK:19 HEAD:20 L_U_ARM:16 L_L_ARM:17 L_HAND:18 R_U_ARM:13 \
             R_L_ARM:14 R_HAND:15 L_U_LEG:7 L_L_LEG:8 L_FOOT:9 R_U_LEG:3 R_L_LEG:4 R_FOOT:5; do
      echo "  <Bone name=\"nodes[${a#*:}]\" alias=\"${a%:*}\"/>"
    done
    echo "</Bones>"
  } > "$T/rfig/bones.cfg"
  cat > "$T/rfig/actions.cfg" <<'CFG'
<Animation_config default="stand">
  <Action name="stand" cancelable="true"><Keyframe path="stand.bvh" time="0.2"/></Action>
</Animation_config>
CFG
  cat > "$T/rfig_wall.xml" <<'XML'
<Scene><Character config="rfig" up="z" scale="1.5"/>
  <Static><Plane name="floor"/><Box name="wall" position="0.45 1 2" size="0.2 2 2"/></Static>
  <Script><Wait seconds="0.3"/><Walk to="0 0 3" speed="1"/><Stop/></Script></Scene>
XML
  ok_if "an A-pose model walking along a wall bakes" ab bake -q "$T/rfig_wall.xml" -o "$T/rfig_wall.bvh" \
    --report "$T/rfig_wall.jsonl"
  check "... its hand lies on the wall while it touches it" python3 -c '
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
gaps = [r["hands"]["left"]["gap"] for r in rows if r["hands"]["left"]["weight"] > 0.99]
sys.exit(not (len(gaps) > 50 and max(gaps) < 0.01))' "$T/rfig_wall.jsonl"
fi
