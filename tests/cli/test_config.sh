#!/bin/sh
# anim-bake config: check on the reference character (standalone keyframes,
# OFFSET warnings, the model's dynamic skirt bones), located errors, the
# reference listing, usage errors.
. tests/cli/lib.sh

PROT=$(need_shared thesis/animations/protagonist/actions.cfg)
FBX=$(need_shared thesis/models/protagonist.fbx)
CFG=$AB_ROOT/testdata/config

expect_exit 0 "--help exits 0" ab config --help
case "$OUT" in *usage:*check*reference*) _ok "--help prints usage" ;; *) _notok "--help prints usage" "$OUT" ;; esac
expect_exit 0 "check --help exits 0" ab config check --help
expect_exit 2 "no subcommand is a usage error" ab config
expect_exit 2 "an unknown subcommand is a usage error" ab config verify
expect_exit 2 "an unknown option is a usage error" ab config check --bogus "$CFG/good"
expect_exit 2 "two folders are a usage error" ab config check "$CFG/good" "$CFG/good"
if [ -w /dev/full ]; then
  run sh -c '"$0" config check "$1" > /dev/full' "$AB_BIN" "$CFG/good"
  check "a report that cannot be written is exit 1" [ "$RC" -eq 1 ]
  case "$ERR" in *"write error on standard output"*) _ok "... and says so" ;; *) _notok "... and says so" "$ERR" ;; esac
else
  skip_test "a report that cannot be written" "no /dev/full"
  skip_test "... and says so" "no /dev/full"
fi
expect_exit 2 "reference takes no arguments" ab config reference extra

ok_if "check a good character" ab config check "$CFG/good"
for want in "rest skeleton: " "(skeleton=): 4 joints, 2 End Sites, 15 channels" "aliases: 3" \
            "dynamic bones (no alias): 1 head" "standalone keyframes: 2" "neutral: " \
            "bend: cancelable, blend in 0.25 s spring (a 0.5, w 6)" "idle (default): not cancelable" \
            "swing: cancelable" "3 frames, 0.5 s"; do
  case "$OUT" in *"$want"*) _ok "check shows '$want'" ;; *) _notok "check shows '$want'" "$OUT" ;; esac
done
case "$ERR" in *"$CFG/good/actions.cfg:15:13: warning: "*offsets.bvh*"the OFFSET of 1 joint differs"*)
  _ok "an OFFSET difference is a located warning" ;; *) _notok "an OFFSET difference is a located warning" "$ERR" ;; esac
expect_exit 0 "-q silences warnings" ab config check -q "$CFG/good"
check "nothing on stderr with -q" test -z "$ERR"

# End Sites whose OFFSETs differ are counted apart from the joints.
ok_if "check a character whose poses differ at End Sites" ab config check "$CFG/end_sites"
case "$ERR" in *"end_sites/actions.cfg:3:12: warning: "*"end_only.bvh: the OFFSET of 1 End Site differs "*"(the End Site of 'head')"*)
  _ok "an End Site alone is not counted as a joint" ;; *) _notok "an End Site alone is not counted as a joint" "$ERR" ;; esac
case "$ERR" in *"end_sites/actions.cfg:4:12: warning: "*"both.bvh: the OFFSETs of 1 joint and 1 End Site differ "*"by up to 0.3 (the End Site of 'arm')"*)
  _ok "a joint and an End Site are counted apart" ;; *) _notok "a joint and an End Site are counted apart" "$ERR" ;; esac
case "$OUT" in *"both.bvh: 1 frame, the OFFSETs of 1 joint and 1 End Site differ from the rest skeleton's (up to 0.3, the End Site of 'arm')"*)
  _ok "... in the summary too" ;; *) _notok "... in the summary too" "$OUT" ;; esac

# Every loader error is exit 1 at its file:line:col.
for c in "missing_file actions.cfg:4:13" "missing_skeleton actions.cfg:1:19" \
         "mismatch_names actions.cfg:6:24" "mismatch_structure actions.cfg:3:12" \
         "unknown_bone bones.cfg:3:8" "unknown_default actions.cfg:1:19" \
         "clip_without_model actions.cfg:5:22"; do
  d=${c%% *} loc=${c#* }
  expect_exit 1 "$d is exit 1" ab config check "$CFG/chars/$d"
  expect_diag "$d is reported at $loc" "$CFG/chars/$d/$loc"
done
expect_exit 1 "a folder without bones.cfg is exit 1" ab config check "$CFG/chars/no_bones"
expect_diag "the missing bones.cfg is named" "$CFG/chars/no_bones/bones.cfg"
expect_exit 1 "a missing folder is exit 1" ab config check "$T/nowhere"
# Several problems in one file: all reported in one run.
mkdir -p "$T/many"
cp "$CFG/good/bones.cfg" "$T/many/"
cp -r "$CFG/good/keyframes" "$T/many/"
cp "$CFG/actions/many_errors.cfg" "$T/many/actions.cfg"
expect_exit 1 "a file with three errors is exit 1" ab config check "$T/many"
check "all three errors are reported" test "$(printf '%s\n' "$ERR" | grep -c ': error: ')" -eq 3
expect_diag "the bad boolean" "$T/many/actions.cfg:2:19"
expect_diag "the bad number" "$T/many/actions.cfg:3:29"
expect_diag "the unknown attribute" "$T/many/actions.cfg:5:19"

# Errors in several files of one folder: every one is reported (bones.cfg,
# actions.cfg, a bone the rest skeleton lacks, inside a pose file, a pose
# that does not match), and the summary counts them.
MANY=$CFG/chars/many_files
expect_exit 1 "a folder with errors in four files is exit 1" ab config check "$MANY"
check "all five errors are reported" test "$(printf '%s\n' "$ERR" | grep -c ': error: ')" -eq 5
for loc in bones.cfg:2:32 actions.cfg:3:23 bones.cfg:3:8 ../../good/keyframes/broken.bvh:12:20 actions.cfg:8:13; do
  expect_diag "check reports $loc" "$MANY/$loc"
done
case "$ERR" in *"$MANY: 5 errors, 0 warnings"*) _ok "the summary counts them" ;; *) _notok "the summary counts them" "$ERR" ;; esac
# A file where the folder should be is said to be one.
expect_exit 1 "config check of a file is bad input" ab config check "$CFG/good/bones.cfg"
case "$ERR" in *"$CFG/good/bones.cfg: error: not a character folder (it is a file)"*) _ok "... that says it is a file" ;;
  *) _notok "... that says it is a file" "$ERR" ;; esac
# Lines end in LF, CR LF or a lone CR in XML configs too: an error in a
# bones.cfg of lone CRs is on its line, not on line 1.
rm -rf "$T/crb" && mkdir -p "$T/crb"
printf '<Bones>\r\t<Bone name="hip" alias="HIP"/>\r\t<Bone name="nope" alias="X" bad="1"/>\r</Bones>\r' > "$T/crb/bones.cfg"
expect_exit 1 "a bones.cfg of lone CRs with an error is exit 1" ab config check "$T/crb"
expect_diag "... located on its line" "$T/crb/bones.cfg:3:30"
# limits.cfg: every error of its own, counted with the rest; its aliases
# against bones.cfg unless bones.cfg has an error; each limit on its bone of
# the rest skeleton when there is one holding every bone of bones.cfg.
LIM=$CFG/limits
ok_if "a good limits.cfg passes" ab config check "$LIM/good"
case "$OUT" in *"limits: $LIM/good/limits.cfg: 2 joints (1 Ball, 1 Hinge)"*) _ok "... and is listed" ;;
  *) _notok "... and is listed" "$OUT" ;; esac
ok_if "a folder without limits.cfg passes" ab config check "$CFG/good"
case "$OUT" in *"limits: none (no limits.cfg)"*) _ok "... and says it has none" ;; *) _notok "... and says it has none" "$OUT" ;; esac
case "$ERR" in *"$CFG/good: 0 errors, 1 warning; no limits.cfg"*) _ok "... in the summary line too" ;;
  *) _notok "... in the summary line too" "$ERR" ;; esac
expect_exit 1 "a broken limits.cfg is exit 1" ab config check "$LIM/broken"
for loc in limits.cfg:3:22 limits.cfg:4:2 limits.cfg:5:30; do
  expect_diag "... reported at $loc" "$LIM/broken/$loc"
done
case "$ERR" in *"$LIM/broken: 3 errors, 0 warnings; limits.cfg checked"*) _ok "... and counted" ;;
  *) _notok "... and counted" "$ERR" ;; esac
check "... and nothing listed" test -z "$OUT"
rm -rf "$T/lim" && mkdir -p "$T/lim"
cp "$LIM/good/bones.cfg" "$T/lim/"
sed 's|../../good/|'"$CFG"'/good/|' "$LIM/good/actions.cfg" > "$T/lim/actions.cfg"
printf '<Limits>\n\t<Ball alias="CHEST" up="30"\n</Limits>\n' > "$T/lim/limits.cfg"
expect_exit 1 "a malformed limits.cfg is exit 1" ab config check "$T/lim"
check "... with one error" test "$(printf '%s\n' "$ERR" | grep -c ': error: ')" -eq 1
case "$ERR" in *"$T/lim/limits.cfg:3:"*": error: "*) _ok "... located in limits.cfg" ;; *) _notok "... located in limits.cfg" "$ERR" ;; esac
expect_exit 1 "limits.cfg naming an unknown alias is exit 1" ab config check "$LIM/unknown_alias"
expect_diag "... at the alias" "$LIM/unknown_alias/limits.cfg:3:9"
case "$ERR" in *"unknown alias 'L_HAND' ($LIM/unknown_alias/bones.cfg defines the aliases)"*) _ok "... naming bones.cfg" ;;
  *) _notok "... naming bones.cfg" "$ERR" ;; esac
expect_exit 1 "errors in bones.cfg and limits.cfg are exit 1" ab config check "$LIM/bones_error"
expect_diag "the bones.cfg error is reported" "$LIM/bones_error/bones.cfg:5:34"
expect_diag "the bad number in limits.cfg is reported" "$LIM/bones_error/limits.cfg:7:36"
check "no alias is reported unknown in its wake" test "$(printf '%s\n' "$ERR" | grep -c ': error: ')" -eq 2
case "$ERR" in *"$LIM/bones_error: 2 errors, 0 warnings; limits.cfg checked for its syntax and values only (bones.cfg has an error)"*)
  _ok "the summary says how far limits.cfg was checked" ;; *) _notok "the summary says how far limits.cfg was checked" "$ERR" ;; esac
expect_exit 1 "a limit its bone of the rest skeleton refuses is exit 1" ab config check "$LIM/on_rest"
expect_diag "... at up_dir" "$LIM/on_rest/limits.cfg:4:22"
# An error on one element does not keep the others off the rest skeleton:
# one run reports the unknown alias and the up_dir along the bone.
rm -rf "$T/lim2" && mkdir -p "$T/lim2"
cp "$LIM/on_rest/bones.cfg" "$T/lim2/"
sed 's|../../good/|'"$CFG"'/good/|' "$LIM/on_rest/actions.cfg" > "$T/lim2/actions.cfg"
sed 's|</Limits>|\t<Ball alias="NOPE" cone="10"/>\n</Limits>|' "$LIM/on_rest/limits.cfg" > "$T/lim2/limits.cfg"
expect_exit 1 "limits.cfg with an unknown alias and a limit its bone refuses" ab config check "$T/lim2"
expect_diag "... reports the unknown alias" "$T/lim2/limits.cfg:6:8"
expect_diag "... and, in the same run, the up_dir along its bone" "$T/lim2/limits.cfg:4:22"
expect_exit 1 "without a rest skeleton, limits.cfg is not put on one" ab config check "$LIM/on_rest" --skeleton "$T/nowhere.bvh"
check "... only the skeleton file is an error" test "$(printf '%s\n' "$ERR" | grep -c ': error: ')" -eq 1
case "$ERR" in *"$LIM/on_rest: 1 error, 0 warnings; limits.cfg checked, not on the rest skeleton (there is none)"*)
  _ok "... and the summary says so" ;; *) _notok "... and the summary says so" "$ERR" ;; esac
rm -rf "$T/lim" && mkdir -p "$T/lim"
cp "$LIM/on_rest/limits.cfg" "$T/lim/"
sed 's|../../good/|'"$CFG"'/good/|' "$LIM/on_rest/actions.cfg" > "$T/lim/actions.cfg"
sed 's|</Bones>|\t<Bone name="tail" alias="TAIL"/>\n</Bones>|' "$LIM/on_rest/bones.cfg" > "$T/lim/bones.cfg"
expect_exit 1 "a bone of bones.cfg the rest skeleton lacks is exit 1" ab config check "$T/lim"
expect_diag "... at the bone" "$T/lim/bones.cfg:5:8"
check "... and limits.cfg is not put on the rest skeleton" test "$(printf '%s\n' "$ERR" | grep -c ': error: ')" -eq 1
case "$ERR" in *"limits.cfg checked, not on the rest skeleton (a bone of bones.cfg is not in it)"*)
  _ok "... as the summary says" ;; *) _notok "... as the summary says" "$ERR" ;; esac
# The embedded character's limits.cfg is the binary's, wherever it runs.
rm -rf "$T/cwd" && mkdir -p "$T/cwd/config/default"
printf '<Limits>\n\t<Ball alias="NOPE"/>\n</Limits>\n' > "$T/cwd/config/default/limits.cfg"
run sh -c 'cd "$1" && "$0" config check' "$AB_BIN" "$T/cwd"
check "the embedded limits.cfg is checked, not one on disk" [ "$RC" -eq 0 ]
case "$OUT" in *"limits: config/default/limits.cfg: 18 joints (14 Ball, 4 Hinge)"*) _ok "... and listed" ;;
  *) _notok "... and listed" "$OUT" ;; esac
# A broken skeleton file: the keyframes are still read for their own errors.
rm -rf "$T/skel" && mkdir -p "$T/skel/keyframes"
cp "$CFG/good/bones.cfg" "$CFG/good/actions.cfg" "$T/skel/"
cp "$CFG/good/keyframes/"*.bvh "$T/skel/keyframes/"
printf 'garbage\n' > "$T/skel/keyframes/rest.bvh"
printf 'HIERARCHY\nROOT x\n' > "$T/skel/keyframes/bend.bvh"
expect_exit 1 "a broken skeleton= file is exit 1" ab config check "$T/skel"
expect_diag "the skeleton file is reported" "$T/skel/keyframes/rest.bvh:1:1"
expect_diag "a broken keyframe is reported too" "$T/skel/keyframes/bend.bvh:3:1"
check "the skeleton file is reported once (keyframes name it too)" test "$(printf '%s\n' "$ERR" | grep -c 'rest.bvh:1:1: error: ')" -eq 1

# What XML forbids though pugixml would take it: an undefined entity, a raw
# '<' in an attribute value, a reference to a character XML does not allow.
for c in "bones/undefined_entity.cfg bones.cfg 3:33 undefined entity '&nbsp;'" \
         "actions/raw_lt.cfg actions.cfg 5:17 '<' inside an attribute value" \
         "actions/bad_char_ref.cfg actions.cfg 3:35 character reference '&#0;'"; do
  set -- $c
  src=$1 dst=$2 loc=$3
  shift 3
  rm -rf "$T/wf" && mkdir -p "$T/wf"
  cp "$CFG/good/bones.cfg" "$CFG/good/actions.cfg" "$T/wf/"
  cp -r "$CFG/good/keyframes" "$T/wf/"
  cp "$CFG/$src" "$T/wf/$dst"
  expect_exit 1 "$src is exit 1" ab config check "$T/wf"
  expect_diag "$src is reported at $loc" "$T/wf/$dst:$loc"
  case "$ERR" in *"$T/wf/$dst:$loc: error: $*"*) _ok "... as: $*" ;; *) _notok "... as: $*" "$ERR" ;; esac
done

ok_if "check the embedded default character" ab config check
case "$OUT" in *"dynamic bones (no alias): 8 skirt_"*) _ok "the default's skirt bones are dynamic" ;;
  *) _notok "the default's skirt bones are dynamic" "$OUT" ;; esac
# Its stand pose's size, and which way its head lies over its feet: what a
# scene's <Character up= scale=> needs (a rig 3 cm tall along Z baked lying
# on the floor, found out by trial).
case "$OUT" in *"stand pose: 0.727256 x 1.71 x 0.44 (X, Y, Z: its joints' extent), the head over the feet along +Y: 1.71 tall"*)
  _ok "the default's stand pose: its size and up axis" ;;
  *) _notok "the default's stand pose: its size and up axis" "$OUT" ;; esac

ok_if "config reference" ab config reference
for want in "<Bones> (root)" "<Bone> in <Bones>" "<Animation_config> (root)" \
            "<Keyframe> in <Animation_config>" "<Action> in <Animation_config>" "<Keyframe> in <Action>" \
            "cancelable=true|false|1|0  default: false" "interpolation_duration=number >= 0 (s)  default: 0.3" \
            "time=number >= 0 (s)  default: 1.0" "interpolation=linear|cosine|spring  default: cosine" \
            "spring_decay=number > 0  default: 1" "spring_frequency=number >= 0 (rad)  default: 8" \
            "default=name  default: the first action" "skeleton=path" "alias=name  required"; do
  case "$OUT" in *"$want"*) _ok "reference lists '$want'" ;; *) _notok "reference lists '$want'" "$OUT" ;; esac
done

if [ -z "$PROT" ]; then
  skip_test "check the reference character" "no ../shared/testdata"
else
  P=$(dirname "$PROT")
  ok_if "check the reference character (warnings only: exit 0)" ab config check "$P"
  for want in "rest skeleton: $P/keyframes/walk_slowest_right.bvh (first keyframe): 19 joints" \
              "standalone keyframes: 6" "  walk_slowest_right: " "  run_fastest_left: " \
              "  fall_absorption_highest: " "jump: not cancelable, blend in 0.05 s" \
              "stand (default): cancelable" "dynamic bones (no alias): 0"; do
    case "$OUT" in *"$want"*) _ok "check shows '$want'" ;; *) _notok "check shows '$want'" "$OUT" ;; esac
  done
  check "two OFFSET warnings (walk_right, walk_left)" test "$(printf '%s\n' "$ERR" | grep -c 'warning: .*OFFSETs')" -eq 2
  case "$ERR" in *"actions.cfg:33:13: warning: "*walk_right.bvh*) _ok "the walk_right warning is located" ;;
    *) _notok "the walk_right warning is located" "$ERR" ;; esac
  case "$ERR" in *"actions.cfg:34:13: warning: "*walk_left.bvh*) _ok "the walk_left warning is located" ;;
    *) _notok "the walk_left warning is located" "$ERR" ;; esac
  if [ -z "$FBX" ]; then
    skip_test "check with the model" "no protagonist.fbx"
  else
    ok_if "check with --model protagonist.fbx" ab config check "$P" --model "$FBX"
    case "$OUT" in *"dynamic bones (no alias): 8"*) _ok "the model has 8 dynamic bones" ;;
      *) _notok "the model has 8 dynamic bones" "$OUT" ;; esac
    for b in lSkirt rSkirt rfSkirt fSkirt lfSkirt lbSkirt bSkirt rbSkirt; do
      case "$OUT" in *"dynamic bones"*" $b"*) _ok "$b is dynamic" ;; *) _notok "$b is dynamic" "$OUT" ;; esac
    done
    case "$OUT" in *"(model): 27 joints"*) _ok "the model's 27 joints are the rest skeleton" ;;
      *) _notok "the model's 27 joints are the rest skeleton" "$OUT" ;; esac
  fi
fi
echo "1..$_n"
