#!/bin/sh
# Runs the libFuzzer targets built by `make fuzz` (build-fuzz/fuzz/fuzz_*).
#   scripts/fuzz.sh --smoke SECONDS        every target for SECONDS each (CI)
#   scripts/fuzz.sh TARGET SECONDS [JOBS]  one long campaign, e.g. fuzz_bvh 3600
# FUZZ_ARGS adds libFuzzer flags, e.g. FUZZ_ARGS=-runs=10000000 stops after
# ten million executions (or SECONDS, whichever comes first).
# Each target NAME uses seeds from testdata/fuzz/NAME/, the dictionary
# testdata/fuzz/NAME.dict when present, the flags in testdata/fuzz/NAME.options
# when present, and first replays every file in
# testdata/fuzz/regress/NAME/ (inputs that once crashed). New corpus entries go
# to build-fuzz/corpus/NAME/, crashes to build-fuzz/crashes/NAME/.
set -eu
B=${FUZZ_BUILD:-build-fuzz}
# Leaks whose allocation stack passes through Assimp are Assimp's.
export LSAN_OPTIONS="suppressions=$PWD/testdata/fuzz/lsan.supp:print_suppressions=0${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
# True when the first stack trace in log $1 passes through libassimp.
in_assimp() {
  awk '/^ +#[0-9]+ 0x/ { seen = 1; if (/libassimp/) hit = 1; next }
       seen { exit } END { exit !hit }' "$1"
}
run_target() { # name seconds jobs
  name=$1 secs=$2 jobs=$3
  bin="$B/fuzz/$name"
  [ -x "$bin" ] || { echo "fuzz: $bin is not built (make fuzz)"; return 1; }
  corpus="$B/corpus/$name"; crashes="$B/crashes/$name"
  mkdir -p "$corpus" "$crashes"
  seeds="testdata/fuzz/$name"; [ -d "$seeds" ] || seeds=""
  dict=""; [ -f "testdata/fuzz/$name.dict" ] && dict="-dict=testdata/fuzz/$name.dict"
  # Extra libFuzzer flags for one target (e.g. a smaller -max_len).
  opts=""; [ -f "testdata/fuzz/$name.options" ] && opts=$(grep -v '^#' "testdata/fuzz/$name.options")
  reg="testdata/fuzz/regress/$name"
  if [ -d "$reg" ] && [ -n "$(ls -A "$reg" 2>/dev/null)" ]; then
    "$bin" -runs=0 "$reg"/* > "$B/$name.regress.log" 2>&1 || { echo "fuzz: $name regression replay failed (see $B/$name.regress.log)"; return 1; }
  fi
  echo "fuzz: $name for ${secs}s"
  # One job runs in this process; more use libFuzzer's fork mode (-jobs
  # would write fuzz-N.log files into the current folder).
  par=""; [ "$jobs" -gt 1 ] && par="-fork=$jobs"
  # shellcheck disable=SC2086
  "$bin" $dict $par -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
    -artifact_prefix="$crashes/" -print_final_stats=1 $opts ${FUZZ_ARGS:-} \
    "$corpus" $seeds > "$B/$name.log" 2>&1 || {
    # A crash, timeout or out-of-memory while Assimp itself runs is Assimp's,
    # not ours (issue 7: report it, do not count it): keep the input, say so,
    # go on. Only the first stack counts (where it stopped): a later "freed
    # here" stack through Assimp would mean our use after its release.
    if in_assimp "$B/$name.log"; then
      echo "fuzz: $name: a crash inside Assimp itself (input kept in $crashes/; see $B/$name.log)"
      return 0
    fi
    echo "fuzz: $name FAILED (see $B/$name.log and $crashes/)"; tail -30 "$B/$name.log"; return 1; }
  # Executions, coverage (cov: edges, ft: features) and what was found.
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$B/$name.log" | tail -1)
  last=$(grep -E '^#[0-9]+' "$B/$name.log" | tail -1)
  cov=$(printf '%s\n' "$last" | sed -n 's/.*cov: \([0-9]*\).*/\1/p')
  ft=$(printf '%s\n' "$last" | sed -n 's/.*ft: \([0-9]*\).*/\1/p')
  found=$(ls "$crashes" | wc -l)
  echo "fuzz: $name: ${execs:-?} executions, cov ${cov:-?}, ft ${ft:-?}, $found crash/hang/leak files"
}

if [ "${1:-}" = "--smoke" ]; then
  secs=${2:-30}; rc=0
  for bin in "$B"/fuzz/fuzz_*; do
    [ -x "$bin" ] || continue
    case "$bin" in *.o) continue ;; esac
    run_target "$(basename "$bin")" "$secs" 1 || rc=1
  done
  exit $rc
fi
[ $# -ge 2 ] || { echo "usage: scripts/fuzz.sh --smoke SECONDS | TARGET SECONDS [JOBS]"; exit 2; }
run_target "$1" "$2" "${3:-1}"
