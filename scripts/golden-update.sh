#!/bin/sh
# Re-renders every golden image (tests/golden/cases.txt) into
# testdata/golden/ with the pinned renderer settings and records the
# renderer in testdata/golden/RENDERER. Never run by CI. Look at every
# image before committing it: it must be lit, shadowed and framed.
# Cases whose shared test data is missing are left as they are.
set -u
BUILD=${BUILD:-build}
AB_ROOT=$PWD
AB_BUILD="$PWD/$BUILD"
AB_BIN="$AB_BUILD/anim-bake"
AB_SHARED=${AB_SHARED:-$(cd .. && pwd)/shared}
. "$AB_ROOT/tests/golden/golden.sh"
status=0
renderer=""

update_one() {
  name=$1 needs=$2; shift 2
  if [ "$needs" != - ] && [ ! -e "$AB_SHARED/testdata/$needs" ]; then
    echo "golden-update: $name skipped ($needs missing)"
    return 0
  fi
  tmp="$GOLDEN_DIR/.$name.tmp.png"
  if r=$(golden_render "$tmp" "$@"); then
    mv "$tmp" "$GOLDEN_DIR/$name.png"
    renderer=$r
    echo "golden-update: $name"
  else
    rm -f "$tmp"
    echo "golden-update: $name FAILED" >&2
    status=1
  fi
}

golden_each update_one
if [ -n "$renderer" ]; then
  printf '%s\n' "$renderer" > "$GOLDEN_DIR/RENDERER"
  echo "golden-update: renderer $renderer"
fi
exit $status
