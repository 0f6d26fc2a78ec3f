#!/bin/sh
# anim-bake play: the queue behaviour on the reference character checked
# frame by frame against its pose files, layers, script files, streaming,
# usage errors and located script errors.
. tests/cli/lib.sh

PROT=$(need_shared thesis/animations/protagonist/actions.cfg)
GOOD=$AB_ROOT/testdata/config/good

# frames_match A FA B FB: frame FA of BVH A and frame FB of BVH B (0-based)
# agree to 1e-5 in every rotation channel and the root's position channels
# (the channels a pose contributes; the layouts must be the same).
frames_match() {
  awk -v fa="$2" -v fb="$4" -v tol=1e-5 '
    FNR == 1 { file++; motion = 0; ncol = 0 }
    !motion {
      if ($1 == "ROOT") root = 1
      else if ($1 == "JOINT") root = 0
      if ($1 == "CHANNELS")
        for (i = 3; i <= NF; i++) { ncol++; use[file, ncol] = ($i ~ /rotation/) || root }
      if ($1 == "MOTION") { motion = 1; k = 0 }
      n[file] = ncol
      next
    }
    { k++ }
    k >= 3 && ((file == 1 && k - 3 == fa) || (file == 2 && k - 3 == fb)) {
      for (i = 1; i <= NF; i++) v[file, i] = $i
      got[file] = NF
    }
    END {
      if (n[1] != n[2] || got[1] != n[1] || got[2] != n[2]) exit 1
      for (i = 1; i <= n[1]; i++) {
        if (!use[1, i]) continue
        d = v[1, i] - v[2, i]; if (d < 0) d = -d
        if (d > tol) exit 1
      }
    }' "$1" "$3"
}
frame_count() { awk '$1 == "Frames:" { print $2; exit }' "$1"; }

expect_exit 0 "--help exits 0" ab play --help
case "$OUT" in *usage:*--script*) _ok "--help prints usage" ;; *) _notok "--help prints usage" "$OUT" ;; esac
expect_exit 2 "no script is a usage error" ab play "$GOOD" --duration 1
expect_exit 2 "two scripts are a usage error" ab play "$GOOD" --script "idle@0" --script-file x --duration 1
expect_exit 2 "no duration is a usage error" ab play "$GOOD" --script "idle@0"
expect_exit 2 "a bad --fps is a usage error" ab play "$GOOD" --script "idle@0" --duration 1 --fps 29.97
expect_exit 2 "a negative --duration is a usage error" ab play "$GOOD" --script "idle@0" --duration -1
expect_exit 2 "a --duration past its limit is a usage error" ab play "$GOOD" --script "idle@0" --duration 1e300
check "... that says the limit" sh -c "printf '%s' \"\$1\" | grep -q '0..1e9'" _ "$ERR"
expect_exit 2 "a malformed --layer is a usage error" ab play "$GOOD" --script "idle@0" --duration 1 --layer bend
expect_exit 2 "a --layer weight above 1 is a usage error" ab play "$GOOD" --script "idle@0" --duration 1 --layer bend:1.5
expect_exit 2 "a malformed script item is a usage error" ab play "$GOOD" --script "idle@0 bend1" --duration 1
expect_exit 2 "script times out of order are a usage error" ab play "$GOOD" --script "bend@1 idle@0.5" --duration 1
expect_exit 2 "an unknown option is a usage error" ab play "$GOOD" --script "idle@0" --duration 1 --bogus
expect_exit 1 "an unknown action is exit 1" ab play "$GOOD" --script "idle@0 fly@0.5" --duration 1 -o "$T/x.bvh"
expect_diag "the unknown action is located in --script" "--script:1:8"
check "a failed run leaves no output file" test ! -e "$T/x.bvh"
expect_exit 1 "an unknown layer is exit 1" ab play "$GOOD" --script "idle@0" --duration 1 --layer fly:0.5 -o "$T/x.bvh"
expect_exit 1 "an unknown mask alias is exit 1" ab play "$GOOD" --script "idle@0" --duration 1 --layer bend:1:mask=HIP,NOPE -o "$T/x.bvh"
case "$ERR" in *"unknown alias 'NOPE'"*) _ok "the unknown alias is named" ;; *) _notok "the unknown alias is named" "$ERR" ;; esac
expect_exit 1 "a broken character is exit 1" ab play "$AB_ROOT/testdata/config/chars/missing_file" --script "stand@0" --duration 1 -o "$T/x.bvh"
expect_diag "the character's error is located" "testdata/config/chars/missing_file/actions.cfg:4:13"
# Errors in several of the character's files: every one is reported, as by config check.
MANY=$AB_ROOT/testdata/config/chars/many_files
expect_exit 1 "a character with errors in four files is exit 1" ab play "$MANY" --script "stand@0" --duration 1 -o "$T/x.bvh"
check "all five errors are reported" test "$(printf '%s\n' "$ERR" | grep -c ': error: ')" -eq 5
for loc in bones.cfg:2:32 actions.cfg:3:23 bones.cfg:3:8 ../../good/keyframes/broken.bvh:12:20 actions.cfg:8:13; do
  expect_diag "play reports $loc" "$MANY/$loc"
done
check "nothing is written" test ! -e "$T/x.bvh"

# Script files: several items per line, comments, located errors.
printf '# warm up\nbend@0   idle@0.5  # then rest\n\nswing@1\n' > "$T/script.txt"
ok_if "a script file plays" ab play "$GOOD" --script-file "$T/script.txt" --duration 2 --fps 10 -o "$T/s.bvh"
printf '\357\273\277' > "$T/bom.txt"; cat "$T/script.txt" >> "$T/bom.txt"
ok_if "a script file with a UTF-8 byte order mark plays" ab play "$GOOD" --script-file "$T/bom.txt" --duration 2 --fps 10 -o "$T/sb.bvh"
check "... the same as without it" cmp -s "$T/s.bvh" "$T/sb.bvh"
printf 'idle@0\nidle@\0001\n' > "$T/nul.txt"
expect_exit 1 "a NUL byte in a script file is exit 1" ab play "$GOOD" --script-file "$T/nul.txt" --duration 1 -o "$T/x.bvh"
expect_diag "... located" "$T/nul.txt:2:6"
check "duration 2 s at 10 fps is 21 frames" test "$(frame_count "$T/s.bvh")" = 21
printf 'bend@0\n  idle@x\n' > "$T/bad.txt"
expect_exit 1 "a bad time in a script file is exit 1" ab play "$GOOD" --script-file "$T/bad.txt" --duration 1 -o "$T/x.bvh"
expect_diag "the bad time is located in the file" "$T/bad.txt:2:8"
# Lines end in LF, CR LF or a lone CR (old Mac files), as in every file read.
printf 'bend@0\r  idle@x\r' > "$T/bad_cr.txt"
expect_exit 1 "a bad time in a script file of lone CRs is exit 1" ab play "$GOOD" --script-file "$T/bad_cr.txt" --duration 1 -o "$T/x.bvh"
expect_diag "... located on its line" "$T/bad_cr.txt:2:8"
printf 'bend@0\nidle@0.5 walk@0.7\n' > "$T/unknown.txt"
expect_exit 1 "an unknown action in a script file is exit 1" ab play "$GOOD" --script-file "$T/unknown.txt" --duration 1 -o "$T/x.bvh"
expect_diag "the unknown action is located in the file" "$T/unknown.txt:2:10"
run ab play "$GOOD" --script "bend@0 idle@5" --duration 1 --fps 10 -o "$T/late.bvh"
case "$ERR" in *"--script:1:8: warning:"*ignored*) _ok "an item after the end warns" ;; *) _notok "an item after the end warns" "$ERR" ;; esac
ab play "$GOOD" --script "bend@0" --duration 0.5 --fps 30000/1001 -o "$T/ntsc.bvh" 2>/dev/null
check "a rational rate: round(0.5 * 29.97) + 1 = 16 frames" test "$(frame_count "$T/ntsc.bvh")" = 16
check "the frame time is 1001/30000" sh -c "grep -q 'Frame Time: 0.0333666' '$T/ntsc.bvh'"
ab play "$GOOD" --script "bend@0" --duration 1 --fps 10 -o - > "$T/stdout.bvh" 2>/dev/null
check "-o - writes the BVH to standard output" test "$(frame_count "$T/stdout.bvh")" = 11
ok_if "the output reads back" ab info "$T/stdout.bvh"
ab play "$GOOD" --script "bend@0 swing@0.3" --duration 1 --fps 10 -o "$T/d1.bvh" 2>/dev/null
ab play "$GOOD" --script "bend@0 swing@0.3" --duration 1 --fps 10 -o "$T/d2.bvh" 2>/dev/null
check "same input, same bytes" cmp -s "$T/d1.bvh" "$T/d2.bvh"

if [ -z "$PROT" ]; then
  skip_test "the reference character's queue behaviour" "no ../shared/testdata"
else
  P=$(dirname "$PROT")
  K=$P/keyframes
  OUT1=$T/p1.bvh
  ok_if "play walk, jump, walk, stand" ab play "$P" --script "walk@0 jump@1.2 walk@1.6 stand@3" \
    --duration 4 --fps 60 -o "$OUT1"
  check "4 s at 60 fps is 241 frames, both ends" test "$(frame_count "$OUT1")" = 241
  # Arrivals (60 fps): walk's snapshot blends 0.2 s into walk_right (frame 12),
  # 0.35 s on to walk_left (33), 0.35 s on to stand (54, the fallback) and
  # holds; jump at 1.2: 0.05 s to crouch (75), 0.1 s to stand (81), 0.1 s on
  # to the stand action (87); walk at 1.6: walk_right at 1.8 (108), walk_left
  # at 2.15 (129), stand at 2.5 (150); stand at 3: stand at 3.3 (198).
  for fp in 0:stand 12:walk_right 33:walk_left 54:stand 71:stand 75:crouch 81:stand 87:stand \
            108:walk_right 129:walk_left 150:stand 198:stand 240:stand; do
    f=${fp%%:*} pose=${fp#*:}
    check "frame $f is $pose.bvh" frames_match "$OUT1" "$f" "$K/$pose.bvh" 0
  done
  if frames_match "$OUT1" 73 "$K/crouch.bvh" 0 || frames_match "$OUT1" 73 "$K/stand.bvh" 0; then
    _notok "frame 73 blends between stand and crouch"
  else
    _ok "frame 73 blends between stand and crouch"
  fi
  # jump may not be interrupted: walk at 1.3 waits for jump's last key.
  OUT2=$T/p2.bvh
  ok_if "play walk, jump, walk at 1.3" ab play "$P" --script "walk@0 jump@1.2 walk@1.3" \
    --duration 2 -o "$OUT2"
  for fp in 75:crouch 81:stand 87:walk_right 108:walk_left; do
    f=${fp%%:*} pose=${fp#*:}
    check "not cancelable: frame $f is $pose.bvh" frames_match "$OUT2" "$f" "$K/$pose.bvh" 0
  done
  # crouch may: walk at 1.3 cuts its 0.4 s blend in short.
  OUT3=$T/p3.bvh
  ok_if "play walk, crouch, walk at 1.3" ab play "$P" --script "walk@0 crouch@1.2 walk@1.3" \
    --duration 2 -o "$OUT3"
  check "cancelable: frame 90 is walk_right.bvh" frames_match "$OUT3" 90 "$K/walk_right.bvh" 0
  if frames_match "$OUT3" 96 "$K/crouch.bvh" 0; then _notok "cancelable: the crouch is never reached"
  else _ok "cancelable: the crouch is never reached"; fi
  run ab play "$P" --script "walk@0 jump@1.2" --duration 1.5 --trace -o "$T/t.bvh"
  case "$ERR" in *"frame 72 t 1.200000: base jump: snapshot -> crouch.bvh u 0.000000 f 0.000000"*)
    _ok "--trace shows the blend and its factor" ;; *) _notok "--trace shows the blend and its factor" "$ERR" ;; esac
  case "$ERR" in *"frame 81 t 1.350000: base jump: stand.bvh -> stand: stand.bvh"*)
    _ok "--trace shows the fallback after jump" ;; *) _notok "--trace shows the fallback after jump" "$ERR" ;; esac
  # Layers: a full override is that pose on every frame; a mask keeps the
  # others untouched.
  ok_if "a full override layer" ab play "$P" --script "walk@0" --duration 1 --fps 10 \
    --layer fall_absorption_lowest:1 -o "$T/l1.bvh"
  check "override weight 1: frame 0 is the layer's pose" frames_match "$T/l1.bvh" 0 "$K/crouch.bvh" 0
  check "override weight 1: frame 7 is the layer's pose" frames_match "$T/l1.bvh" 7 "$K/crouch.bvh" 0
  ab play "$P" --script "walk@0" --duration 1 --fps 10 -o "$T/l0.bvh" 2>/dev/null
  ok_if "a masked layer" ab play "$P" --script "walk@0" --duration 1 --fps 10 \
    --layer crouch:0.8:mask=R_HAND,R_L_ARM -o "$T/lm.bvh"
  # Columns 37-42 are rForeArm's and rHand's rotations (R_L_ARM, R_HAND).
  check "the masked layer changes only the masked joints" awk '
    NR == FNR { if ($1 == "MOTION") m = 1; else if (m && ++k == 9) split($0, a); next }
    $1 == "MOTION" { m2 = 1; next }
    m2 && ++k2 == 9 { n = split($0, b); changed = 0
      for (i = 1; i <= n; i++) {
        inside = i >= 37 && i <= 42
        if (a[i] != b[i] && !inside) exit 1
        if (a[i] != b[i]) changed++
      }
      if (!changed) exit 1 }' "$T/l0.bvh" "$T/lm.bvh"
  ok_if "an additive layer" ab play "$P" --script "walk@0" --duration 1 --fps 10 \
    --layer walk_slowest_left:0.5:additive:mask=L_U_ARM -o "$T/la.bvh"
  # Streaming: the output is written as frames are made; peak memory does
  # not grow with the duration.
  if [ -x /usr/bin/time ]; then
    /usr/bin/time -f %M -o "$T/rss1" "$AB_BIN" play "$P" --script "walk@0 jump@3" --duration 30 -o - 2>/dev/null | wc -l > "$T/n1"
    /usr/bin/time -f %M -o "$T/rss2" "$AB_BIN" play "$P" --script "walk@0 jump@3" --duration 600 -o - 2>/dev/null | wc -l > "$T/n2"
    check "600 s at 60 fps streams 36001 frames" test "$(cat "$T/n2")" -eq $((36001 + $(cat "$T/n1") - 1801))
    check "peak RSS of 600 s is within 2 MB of 30 s ($(cat "$T/rss1") vs $(cat "$T/rss2") KB)" \
      test "$(cat "$T/rss2")" -lt $(($(cat "$T/rss1") + 2048))
  else
    skip_test "peak RSS independent of duration" "no /usr/bin/time"
  fi
fi
# --skeleton: the rest skeleton (and so every OFFSET written) comes from it.
ok_if "--skeleton picks the rest skeleton" ab play "$GOOD" --skeleton "$GOOD/keyframes/offsets.bvh" \
  --script "bend@0" --duration 0.5 --fps 10 -o "$T/sk.bvh"
check "the spine OFFSET is the --skeleton file's" sh -c "grep -A2 'JOINT spine' '$T/sk.bvh' | grep -q 'OFFSET 0.000000 0.600000 0.000000'"
ab play "$GOOD" --script "bend@0" --duration 0.5 --fps 10 -o "$T/nosk.bvh" 2>/dev/null
check "without it, skeleton= (rest.bvh)" sh -c "grep -A2 'JOINT spine' '$T/nosk.bvh' | grep -q 'OFFSET 0.000000 0.500000 0.000000'"
FBX=$(need_shared thesis/models/protagonist.fbx)
if [ -n "$FBX" ]; then
  ok_if "--model: actions made of the model's clips" ab play "$AB_ROOT/testdata/config/model_clips" \
    --model "$FBX" --script "kick@0 box@0.5" --duration 1 --fps 30 -o "$T/model.bvh"
  run ab info "$T/model.bvh"
  case "$OUT" in *"joints: 27 (and 0 End Sites)"*"frames: 31 read"*) _ok "the output has the model's 27 joints" ;;
    *) _notok "the output has the model's 27 joints" "$OUT" ;; esac
else
  skip_test "--model" "no protagonist.fbx"
fi
ok_if "the embedded default character plays with a wave layer" ab play --script "walk@0 stand@1" \
  --duration 2 --layer wave:0.8:mask=R_COLLAR,R_U_ARM,R_L_ARM,R_HAND -o "$T/default.bvh"

# A layer below weight 1 stays continuous where the shortest path from the
# base to the layer swaps arcs: the wave of anim-bake-play(1) overshoots
# (spring) past half a turn from the standing arm, and r_hand.End moved
# 0.89 m in one frame at weight 0.8 (1.26 m at 0.5). With the arc kept from
# frame to frame a still base turns at most 1/sin(135 deg) = 1.41 times as
# fast as the layer (AB_BLEND_TRACK_MAX_TURN), so no joint may move more in
# one frame than 1.5 times the most one moves with the layer at weight 1.
PY=python3; [ -x /usr/bin/python3 ] && PY=/usr/bin/python3
WAVE_MASK=mask=R_COLLAR,R_U_ARM,R_L_ARM,R_HAND
# max_step POSITIONS.json: "STEP JOINT FRAME", the largest move of a joint
# between consecutive frames and where it happens.
max_step() {
  "$PY" -c '
import json, math, sys
frames = json.load(open(sys.argv[1]))["frames"]
keys = sorted(frames, key=int)
print("%.6f %s %s" % max((math.dist(frames[a][j], frames[b][j]), j, b)
                         for a, b in zip(keys, keys[1:]) for j in frames[a]))' "$1"
}
if ! command -v "$PY" > /dev/null 2>&1; then
  skip_test "a wave layer below weight 1 is continuous" "no python3"
else
  ab play --script "walk@0" --duration 3 --layer "wave:1:$WAVE_MASK" -o "$T/wave1.bvh" 2>/dev/null
  ab positions "$T/wave1.bvh" --frames all -o "$T/wave1.json"
  full=$(max_step "$T/wave1.json")
  for w in 0.8 0.5; do
    ok_if "the wave example at weight $w plays" ab play --script "walk@0" --duration 3 \
      --layer "wave:$w:$WAVE_MASK" -o "$T/wave$w.bvh"
    ab positions "$T/wave$w.bvh" --frames all -o "$T/wave$w.json"
    step=$(max_step "$T/wave$w.json")
    check "weight $w: no joint jumps (largest step $step; weight 1: $full)" \
      awk -v a="${step%% *}" -v b="${full%% *}" 'BEGIN { exit !(b > 0 && a <= 1.5 * b) }'
  done
fi
echo "1..$_n"
