#!/bin/sh
# Runs every test: unit binaries (cmocka, TAP output) and CLI scripts (TAP
# lines from tests/cli/lib.sh). Ends with "N passed, N failed, N skipped".
# Environment: BUILD (build folder), AB_SHARED (default ../shared), CI.
set -u
BUILD=${BUILD:-build}
export AB_BIN="$PWD/$BUILD/anim-bake"
export AB_SHARED=${AB_SHARED:-$(cd .. && pwd)/shared}
export AB_ROOT="$PWD"
export AB_BUILD="$PWD/$BUILD"
export CMOCKA_MESSAGE_OUTPUT=TAP
export MESA_SHADER_CACHE_DIR="$PWD/$BUILD/mesa-cache"
export LSAN_OPTIONS="suppressions=$PWD/tests/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
log="$BUILD/test-log.txt"
: > "$log"
pass=0 fail=0 skip=0

# Reads TAP on stdin; prints one FAIL line per failed test, then "p f s".
count() {
  awk -v name="$1" '
    /^ok / { if ($0 ~ /# [Ss][Kk][Ii][Pp]/) s++; else p++; next }
    /^not ok / { f++; print "FAIL " name ": " $0; next }
    END { printf "%d %d %d\n", p, f, s }'
}

run_one() { # name, command...
  name=$1; shift
  out=$("$@" 2>&1); rc=$?
  printf '%s\n' "== $name (exit $rc)" "$out" >> "$log"
  res=$(printf '%s\n' "$out" | count "$name")
  printf '%s\n' "$res" | sed '$d'
  set -- $(printf '%s\n' "$res" | tail -n 1)
  p=$1 f=$2 s=$3
  # A binary that crashed or exited non-zero without reporting a failure counts as one.
  if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then
    f=1; echo "FAIL $name: exited with status $rc (see $log)"
  fi
  if [ "$p" -eq 0 ] && [ "$f" -eq 0 ] && [ "$s" -eq 0 ]; then
    f=1; echo "FAIL $name: reported no test (see $log)"
  fi
  pass=$((pass + p)); fail=$((fail + f)); skip=$((skip + s))
  printf '%-40s %3d passed %3d failed %3d skipped\n' "$name" "$p" "$f" "$s"
}

for t in "$BUILD"/tests/test_*; do
  [ -x "$t" ] || continue
  case "$t" in *.tmp|*.o) continue ;; esac
  run_one "unit/$(basename "$t")" "$t"
done
for t in tests/cli/test_*.sh; do
  [ -f "$t" ] || continue
  run_one "cli/$(basename "$t" .sh)" sh "$t"
done
echo "log: $log"
echo "$pass passed, $fail failed, $skip skipped"
[ "$fail" -eq 0 ]
