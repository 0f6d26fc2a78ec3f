#!/bin/sh
# Outputs are atomic: anim-bake killed with SIGKILL in the middle of writing
# leaves the previous file under the final name intact (or no file there if
# there was none). What a killed run can leave behind is its temporary
# sibling NAME.tmp-XXXXXX (a process killed with SIGKILL cannot remove it);
# the final name never holds a partial file.
#   convert: a large BVH (resampled up, so the writer runs for a while)
#   render:  several 1280x720 EXR frames; frames written before the kill are
#            complete files, the others keep their previous content.
. tests/cli/lib.sh

# A chain of 20 joints (63 channels) and 3000 frames at 30 fps.
awk 'BEGIN {
  print "HIERARCHY"; print "ROOT J0"; print "{"; print "OFFSET 0 0 0"
  print "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
  for (j = 1; j < 20; j++) {
    print "JOINT J" j; print "{"; print "OFFSET 0 1 0"
    print "CHANNELS 3 Zrotation Xrotation Yrotation"
  }
  print "End Site"; print "{"; print "OFFSET 0 1 0"; print "}"
  for (j = 0; j < 20; j++) print "}"
  print "MOTION"; print "Frames: 3000"; print "Frame Time: 0.0333333"
  for (f = 0; f < 3000; f++) {
    line = sprintf("%.4f 0 %.4f", f * 0.01, f * 0.02)
    for (c = 3; c < 63; c++) line = line sprintf(" %.4f", 30 * sin(f * 0.05 + c))
    print line
  }
}' > "$T/big.bvh"

# Runs "$@" in the background and kills it with SIGKILL as soon as a
# temporary file matching $1 (a glob) exists and, when $2 is "data", holds
# bytes. Sets KILLED=1 when the process was killed before it finished and
# TMP to the temporary file seen.
KILLED=0 TMP=""
kill_when_tmp() {
  pattern=$1 need=$2; shift 2
  "$@" > /dev/null 2>&1 &
  pid=$!
  KILLED=0 TMP=""
  i=0
  while [ $i -lt 200000 ]; do
    for f in $pattern; do
      [ -e "$f" ] || continue
      if [ "$need" != data ] || [ -s "$f" ]; then
        kill -"${KILL_SIG:-9}" "$pid" 2> /dev/null && KILLED=1 TMP=$f
        break 2
      fi
    done
    kill -0 "$pid" 2> /dev/null || break
    i=$((i + 1))
  done
  wait "$pid" 2> /dev/null
  rc=$?
  [ "$KILLED" -eq 1 ] && [ "$rc" -ne $((128 + ${KILL_SIG:-9})) ] && KILLED=0
  return 0
}

# ---- convert over an existing file ---------------------------------------------------
printf 'PREVIOUS CONTENT\n' > "$T/out.bvh"
cp "$T/out.bvh" "$T/before.bvh"
kill_when_tmp "$T/out.bvh.tmp-*" data "$AB_BIN" convert "$T/big.bvh" -o "$T/out.bvh" --fps 3000 -q
check "convert: killed while writing its temporary file" [ "$KILLED" -eq 1 ]
check "convert: the temporary file holds a partial write" [ -s "$TMP" ]
check "convert: the previous file is intact" cmp -s "$T/out.bvh" "$T/before.bvh"
n=$(ls "$T" | grep -c '^out\.bvh')
check "convert: only the file and one temporary sibling ($n)" [ "$n" -eq 2 ]
rm -f "$T"/out.bvh.tmp-*

# ---- convert to a new name -----------------------------------------------------------
kill_when_tmp "$T/new.bvh.tmp-*" data "$AB_BIN" convert "$T/big.bvh" -o "$T/new.bvh" --fps 3000 -q
check "convert (new file): killed while writing" [ "$KILLED" -eq 1 ]
check "convert (new file): nothing under the final name" [ ! -e "$T/new.bvh" ]
rm -f "$T"/new.bvh.tmp-*

# ---- SIGTERM (kill's default) and SIGHUP: the run removes its temporary file --------
for sig in 15 1; do
  printf 'PREVIOUS CONTENT\n' > "$T/out.bvh"
  KILL_SIG=$sig kill_when_tmp "$T/out.bvh.tmp-*" data "$AB_BIN" convert "$T/big.bvh" -o "$T/out.bvh" --fps 3000 -q
  check "convert: stopped by signal $sig while writing" [ "$KILLED" -eq 1 ]
  check "convert (signal $sig): the previous file is intact" cmp -s "$T/out.bvh" "$T/before.bvh"
  check "convert (signal $sig): no temporary file is left" [ -z "$(ls "$T" | grep 'out\.bvh\.tmp-')" ]
done

# The same conversion left alone completes, and its output reads back.
ok_if "convert: the same run completes when not killed" \
  "$AB_BIN" convert "$T/big.bvh" -o "$T/out.bvh" --fps 300 -q
run "$AB_BIN" info "$T/out.bvh"
case "$OUT" in *"30000"*|*"29991"*) _ok "convert: the completed file reads back" ;;
  *) _notok "convert: the completed file reads back" "$OUT" "$ERR" ;; esac
check "convert: no temporary file after a completed run" [ -z "$(ls "$T" | grep 'tmp-')" ]

# ---- render EXR frames over existing ones --------------------------------------------
mkdir "$T/r"
for f in 0000 0001 0002 0003 0004 0005; do printf 'OLD %s\n' "$f" > "$T/r/$f.exr"; done
cp -r "$T/r" "$T/r.before"
# Kill once the second frame's temporary file exists: the first frame is
# written and synced, the second is being written. Frames go in place only
# together, after the last, so every frame keeps its previous content.
kill_when_tmp "$T/r/0001.exr.tmp-*" any "$AB_BIN" render "$T/big.bvh" --frames 0:6 \
  --size 1280x720 --exr "$T/r/%04d.exr" --aov depth,normal -q
check "render: killed while writing an EXR" [ "$KILLED" -eq 1 ]
for f in 0000 0001 0002 0003 0004 0005; do
  check "render: frame $f keeps its previous content" cmp -s "$T/r/$f.exr" "$T/r.before/$f.exr"
done
extra=$(ls "$T/r" | grep -v '^000[0-5]\.exr$' | grep -v '^000[01]\.exr\.tmp-' | wc -l)
check "render: nothing else in the folder" [ "$extra" -eq 0 ]
rm -f "$T"/r/*.tmp-*
# A run that fails on a later frame (a folder where its file would go)
# changes none of the files before it.
rm "$T/r/0003.exr"; mkdir "$T/r/0003.exr"
run "$AB_BIN" render "$T/big.bvh" --frames 0:6 --size 64x48 --exr "$T/r/%04d.exr" -q
check "render: a clash on a later frame is exit 1" [ "$RC" -eq 1 ]
for f in 0000 0001 0002 0004 0005; do
  check "render (clash): frame $f keeps its previous content" cmp -s "$T/r/$f.exr" "$T/r.before/$f.exr"
done
check "render (clash): no temporary file is left" [ -z "$(ls "$T/r" | grep 'tmp-')" ]

echo "1..$_n"
