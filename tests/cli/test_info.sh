#!/bin/sh
# anim-bake info: text and JSON summaries, the extent, per-joint orders,
# declared vs read frame counts, stdin, errors.
. tests/cli/lib.sh

CMU=$(need_shared cmu/01_01_first240.bvh)
# The system interpreter starts fastest; any python3 will do.
PY=python3; [ -x /usr/bin/python3 ] && PY=/usr/bin/python3
have_py() { command -v "$PY" > /dev/null 2>&1; }
BOXING=/usr/share/assimp/models/BVH/Boxing_Toes.bvh

# Authored: a different rotation order per joint, names with ':' and
# spaces, 6 channels on a non-root joint, CRLF line ends, 2 frames.
printf 'HIERARCHY\r\nROOT mixamorig:Hips\r\n{\r\n\tOFFSET 0 0 0\r\n\tCHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation\r\n\tJOINT Left Arm\r\n\t{\r\n\t\tOFFSET 1 0 0\r\n\t\tCHANNELS 6 Xposition Yposition Zposition Xrotation Zrotation Yrotation\r\n\t\tEnd Site\r\n\t\t{\r\n\t\t\tOFFSET 0 -2 0\r\n\t\t}\r\n\t}\r\n}\r\nMOTION\r\nFrames: 2\r\nFrame Time: 0.04\r\n0 0 0 0 0 0 1 0 0 0 0 0\r\n0 4 0 0 0 0 3 0 0 0 0 0\r\n' > "$T/mixed.bvh"

expect_exit 0 "--help exits 0" ab info --help
case "$OUT" in *usage:*) _ok "--help prints usage" ;; *) _notok "--help prints usage" "$OUT" ;; esac
case "$OUT" in *"FILE.bvh|MODEL"*clips*) _ok "--help says it reads models" ;; *) _notok "--help says it reads models" "$OUT" ;; esac
expect_exit 2 "unknown option is a usage error" ab info --bogus "$T/mixed.bvh"
expect_exit 2 "no file is a usage error" ab info
expect_exit 2 "two files are a usage error" ab info "$T/mixed.bvh" "$T/mixed.bvh"

ok_if "info on an authored clip" ab info "$T/mixed.bvh"
for want in "frames: 2 read, 2 declared" "frame time: 0.04 s (25 fps)" "joints: 2 (and 1 End Sites)" \
            "mixamorig:Hips  root" "Left Arm  parent mixamorig:Hips" "order YXZ" "order XZY" \
            "Left Arm.End  parent Left Arm" "extent: min 0 -2 0, max 3 4 0"; do
  case "$OUT" in *"$want"*) _ok "text shows '$want'" ;; *) _notok "text shows '$want'" "$OUT" ;; esac
done
ab info - < "$T/mixed.bvh" > "$T/stdin.txt"
ab info "$T/mixed.bvh" > "$T/file.txt"
check "standard input gives the same summary" sh -c "diff '$T/stdin.txt' '$T/file.txt' | grep -q '^[<>] file:' && [ \$(diff '$T/stdin.txt' '$T/file.txt' | grep -c '^[<>]') -eq 2 ]"

if have_py; then
  run ab info --json "$T/mixed.bvh"
  printf '%s\n' "$OUT" > "$T/mixed.json"
  check "--json has the documented fields" $PY - "$T/mixed.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
assert d["format"] == "bvh" and d["frames"] == 2 and d["frames_declared"] == 2
assert d["frame_time"] == 0.04 and d["rate"] == "25" and d["fps"] == 25
assert d["joint_count"] == 2 and d["end_sites"] == 1 and d["channels"] == 12
assert d["extent"] == {"min": [0, -2, 0], "max": [3, 4, 0], "size": [3, 6, 0]}, d["extent"]
j = d["joints"]
assert [x["name"] for x in j] == ["mixamorig:Hips", "Left Arm", "Left Arm.End"]
assert j[0]["parent"] is None and j[1]["parent"] == "mixamorig:Hips" and j[2]["end_site"]
assert j[0]["order"] == "YXZ" and j[1]["order"] == "XZY" and j[2]["order"] is None
assert j[1]["channels"] == ["Xposition", "Yposition", "Zposition", "Xrotation", "Zrotation", "Yrotation"]
assert j[1]["offset"] == [1, 0, 0]
PY
fi

printf 'HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Xrotation Yrotation Wrotation\n' > "$T/bad.bvh"
expect_exit 1 "a malformed BVH is exit 1" ab info "$T/bad.bvh"
expect_diag "the error names the bad channel's location" "$T/bad.bvh:5:33"
: > "$T/empty.bvh"
expect_exit 1 "an empty file is exit 1" ab info "$T/empty.bvh"
expect_diag "the empty file's error is at 1:1" "$T/empty.bvh:1:1"
expect_exit 1 "a missing file is exit 1" ab info "$T/missing.bvh"
# A stream that is not BVH fails at its first word, not after it has been
# read to its end: an endless one (yes, /dev/zero) is refused at once, not
# after 4 GiB of it (the input limit). (No ulimit -v: the sanitizer build
# reserves more address space than any bound would leave.)
run sh -c "yes | '$AB_BIN' info -"
case "$RC:$ERR" in 1:*"-:1:1: error: expected HIERARCHY, found 'y'"*) _ok "an endless stream that is not BVH is refused at its first word" ;;
  *) _notok "an endless stream that is not BVH is refused at its first word" "exit $RC" "$ERR" ;; esac
run "$AB_BIN" positions /dev/zero
case "$RC:$ERR" in 1:*"/dev/zero:1:1: error: expected HIERARCHY"*) _ok "... /dev/zero too" ;;
  *) _notok "... /dev/zero too" "exit $RC" "$ERR" ;; esac

if [ -z "$CMU" ]; then
  skip_test "info on the CMU clip" "no ../shared/testdata"
else
  ok_if "info on the CMU clip" ab info "$CMU"
  for want in "joints: 31 (and 7 End Sites), 96 channels per frame" "frames: 240 read, 240 declared" \
              "frame time: 0.0083333 s (120 fps)" "order ZYX"; do
    case "$OUT" in *"$want"*) _ok "CMU text shows '$want'" ;; *) _notok "CMU text shows '$want'" "$OUT" ;; esac
  done
  if have_py; then
    ab info --json "$CMU" > "$T/cmu.json"
    # The extent is the bounding box of every position Blender computed.
    check "the CMU extent is the box of Blender's positions (1e-4)" $PY - "$T/cmu.json" "${CMU%.bvh}.blender.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1])); b = json.load(open(sys.argv[2]))
pts = [p for f in b["frames"].values() for j, p in f.items() if not j.endswith(".End")]
lo = [min(p[i] for p in pts) for i in range(3)]; hi = [max(p[i] for p in pts) for i in range(3)]
e = d["extent"]
# End Sites may only widen the box.
for i in range(3):
    assert e["min"][i] <= lo[i] + 1e-4 and e["max"][i] >= hi[i] - 1e-4, (e, lo, hi)
allp = [p for f in json.load(open(sys.argv[2].replace(".blender.", ".three.")))["frames"].values() for p in f.values()]
lo = [min(p[i] for p in allp) for i in range(3)]; hi = [max(p[i] for p in allp) for i in range(3)]
for i in range(3):
    assert abs(e["min"][i] - lo[i]) < 1e-4 and abs(e["max"][i] - hi[i]) < 1e-4, (e, lo, hi)
PY
  fi
fi

if [ -e "$BOXING" ]; then
  run ab info "$BOXING"
  case "$OUT" in *"frames: 3069 read, 3069 declared"*) _ok "Boxing_Toes keeps the declared 3069 frames" ;;
    *) _notok "Boxing_Toes keeps the declared 3069 frames" "$OUT" ;; esac
  case "$ERR" in *warning:*) _ok "the extra data line is a warning" ;; *) _notok "the extra data line is a warning" "$ERR" ;; esac
  expect_exit 0 "-q silences the warning" ab info -q "$BOXING"
  check "nothing on stderr with -q" test -z "$ERR"
else
  skip_test "Boxing_Toes declared vs read frames" "assimp-testmodels not installed"
fi
# Any format Assimp imports is a model, whatever its extension's case: a
# static OBJ mesh has 0 joints, not a BVH syntax error.
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' > "$T/tri.OBJ"
ok_if "info on a static OBJ mesh" ab info "$T/tri.OBJ"
case "$OUT" in *"format: Wavefront Object Importer"*"joints: 0"*) _ok "a static mesh is read as a model" ;;
  *) _notok "a static mesh is read as a model" "$OUT" ;; esac
printf 'HIERARCHY\nROOT a\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Xposition Yposition Zposition\n\tEnd Site\n\t{\n\t\tOFFSET 0 1 0\n\t}\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0\n' > "$T/clip.mocap"
ok_if "an unknown extension is read as BVH" ab info "$T/clip.mocap"

# A model on which Assimp 5.2.5 itself crashes (testdata/fuzz/assimp/): a
# located error and status 1, not a bare segmentation fault.
SEGV="$AB_ROOT/testdata/fuzz/assimp/glb_segv_in_assimp.glb"
expect_exit 1 "a crash inside Assimp is a clean failure" ab info "$SEGV"
expect_diag "the crash inside Assimp names the file" "$SEGV"
case "$ERR" in *"Assimp crashed reading this file (SIGSEGV)"*) _ok "the crash inside Assimp is explained" ;;
  *) _notok "the crash inside Assimp is explained" "$ERR" ;; esac
echo "1..$_n"
