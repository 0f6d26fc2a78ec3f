#!/bin/sh
# Runs every benchmark binary ($BUILD/bench/bench_*) in turn, with no
# arguments. Benchmarks print figures; they never fail on time, so the exit
# status is non-zero only when one of them breaks.
set -u
BUILD=${BUILD:-build}
export AB_SHARED=${AB_SHARED:-$(cd .. && pwd)/shared}
status=0
found=0
for b in "$BUILD"/bench/bench_*; do
  [ -x "$b" ] || continue
  case "$b" in *.o|*.d|*.tmp) continue ;; esac
  found=1
  echo "== $(basename "$b")"
  "$b" || { echo "bench: $(basename "$b") exited with status $?"; status=1; }
done
[ "$found" -eq 1 ] || echo "bench: no benchmarks in $BUILD/bench"
exit $status
