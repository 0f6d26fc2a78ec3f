# Helpers for CLI tests: sourced by tests/cli/test_*.sh, which print TAP lines.
#   ok_if NAME COMMAND...        passes when COMMAND exits 0
#   expect_exit CODE NAME CMD... passes when CMD exits CODE; its stderr is in $ERR, stdout in $OUT
#   expect_diag NAME LOC         passes when $ERR contains "LOC: error:" (LOC = path:line:col)
#   need_shared REL              echoes the path of ../shared/testdata/REL or skips the script
#   skip_test NAME WHY
# A temporary folder $T is made per script and removed at the end.
set -u
AB_BIN=${AB_BIN:-$PWD/build/anim-bake}
AB_SHARED=${AB_SHARED:-$(cd .. && pwd)/shared}
AB_ROOT=${AB_ROOT:-$PWD}
T=$(mktemp -d "${TMPDIR:-/tmp}/ab-cli.XXXXXX")
trap 'rm -rf "$T"' EXIT
_n=0
OUT="" ERR="" RC=0

_ok() { _n=$((_n + 1)); echo "ok $_n - $1"; }
_notok() { _n=$((_n + 1)); echo "not ok $_n - $1"; shift; for l in "$@"; do printf '#   %s\n' "$l"; done; }
skip_test() { _n=$((_n + 1)); echo "ok $_n - $1 # SKIP $2"; }

ab() { "$AB_BIN" "$@"; }

run() { # COMMAND...: captures stdout, stderr and status
  "$@" > "$T/.out" 2> "$T/.err"; RC=$?
  OUT=$(cat "$T/.out"); ERR=$(cat "$T/.err")
}

ok_if() {
  name=$1; shift
  run "$@"
  if [ "$RC" -eq 0 ]; then _ok "$name"; else _notok "$name" "exit $RC" "$ERR"; fi
}

expect_exit() {
  code=$1 name=$2; shift 2
  run "$@"
  if [ "$RC" -eq "$code" ]; then _ok "$name"; else _notok "$name" "expected exit $code, got $RC" "$ERR"; fi
}

expect_diag() { # NAME LOCATION: the last command's stderr names that location
  case "$ERR" in
    *"$2: error:"*) _ok "$1" ;;
    *) _notok "$1" "expected '$2: error:' in stderr" "$ERR" ;;
  esac
}

check() { # NAME CONDITION...: passes when the test command succeeds
  name=$1; shift
  if "$@"; then _ok "$name"; else _notok "$name" "condition failed: $*"; fi
}

need_shared() {
  if [ -e "$AB_SHARED/testdata/$1" ]; then
    echo "$AB_SHARED/testdata/$1"
  elif [ "${CI:-}" = true ]; then
    echo "not ok - missing shared test data $1 (CI requires it)" >&2
    echo "/nonexistent/$1"
  else
    echo ""
  fi
}
