#!/bin/sh
# make lint: the man pages (mandoc), then cppcheck and clang-tidy on core/.
# Findings that were looked at and are not bugs are listed, each with its
# reason, in scripts/lint.supp; any other finding fails. clang-tidy runs the
# clang static analyzer and the bugprone checks, except the ones below.
# Needs cppcheck and clang-tidy-14 (packages cppcheck, clang-tidy).
set -u
cd "$(dirname "$0")/.."
JOBS=${JOBS:-2}
out=${TMPDIR:-/tmp}/ab-lint.$$
mkdir -p "$out"
trap 'rm -rf "$out"' EXIT
rc=0

mandoc -Tlint -W warning man/*.[15] || rc=1

for tool in cppcheck clang-tidy-14; do
  command -v "$tool" > /dev/null || { echo "lint: $tool is not installed"; exit 1; }
done

FLAGS="-std=c11 -I. -D_POSIX_C_SOURCE=200809L -DAB_VERSION=\"lint\""
SYS="-isystem /usr/include/bullet -isystem /usr/include/OpenEXR -isystem /usr/include/stb"

# cppcheck: warnings, style, performance, portability; one line per finding.
cppcheck --quiet --std=c11 --enable=warning,style,performance,portability \
  --suppress=missingIncludeSystem --inline-suppr -I. -D_POSIX_C_SOURCE=200809L \
  --template='cppcheck {file} {id} {message}' core/*.c 2> "$out/cppcheck.txt"

# Checks left out, and why:
#   security.insecureAPI.DeprecatedOrUnsafeBufferHandling  wants C11 Annex K
#       (memcpy_s ...), which glibc does not provide
#   valist.Uninitialized  clang 14 reports every vsnprintf(..., ap) after
#       va_start as uninitialised (a false positive of that checker)
#   bugprone-easily-swappable-parameters  a naming-style check
#   bugprone-implicit-widening-of-multiplication-result  the products are of
#       small constants (block sizes, buffer sizes) or of sizes already checked
#   bugprone-narrowing-conversions  frame and key counts to double, exact below 2^53
#   bugprone-reserved-identifier  _DEFAULT_SOURCE / _GNU_SOURCE are the
#       feature-test macros the C library asks for
#   bugprone-macro-parentheses  KEY_SEARCH's output argument is an lvalue
#   bugprone-sizeof-expression  `sizeof *p` for arrays of pointers is meant
#   bugprone-branch-clone  branches that do the same thing for different reasons
CHECKS='-*,clang-analyzer-*,-clang-analyzer-security.insecureAPI.DeprecatedOrUnsafeBufferHandling'
CHECKS="$CHECKS,-clang-analyzer-valist.Uninitialized,bugprone-*"
CHECKS="$CHECKS,-bugprone-easily-swappable-parameters,-bugprone-implicit-widening-of-multiplication-result"
CHECKS="$CHECKS,-bugprone-narrowing-conversions,-bugprone-reserved-identifier"
CHECKS="$CHECKS,-bugprone-macro-parentheses,-bugprone-sizeof-expression,-bugprone-branch-clone"
export CHECKS FLAGS SYS
# shellcheck disable=SC2016
ls core/*.c | xargs -P "$JOBS" -n 1 sh -c \
  'clang-tidy-14 --quiet -checks="$CHECKS" "$1" -- $FLAGS $SYS 2>/dev/null > "'"$out"'/tidy.$(basename "$1").txt"' sh
cat "$out"/tidy.*.txt | grep -E ': (warning|error):' | \
  sed -E "s|^$PWD/||; s|^\./||; s|^([^:]+):[0-9]+:[0-9]+: (warning\|error): (.*) \[([^]]+)\]\$|clang-tidy \1 \4 \3|" \
  | sort -u > "$out/tidy.txt"

# Drop what lint.supp lists; print and count the rest.
cat "$out/cppcheck.txt" "$out/tidy.txt" | awk '
  FNR == NR {
    if ($0 ~ /^[ \t]*(#|$)/) next
    line = $0; sub(/[ \t]+#.*$/, "", line)
    n = split(line, f, " ")
    frag = line; sub(/^[^ ]+ [^ ]+ [^ ]+ /, "", frag); gsub(/^'\''|'\''$/, "", frag)
    key[++k] = f[1] " " f[2] " " f[3]; want[k] = frag; used[k] = 0
    next
  }
  /^[ \t]*$/ { next }
  {
    split($0, g, " "); head = g[1] " " g[2] " " g[3]
    for (i = 1; i <= k; i++)
      if (key[i] == head && index($0, want[i]) > 0) { used[i]++; next }
    print "lint: " $0; bad++
  }
  END {
    for (i = 1; i <= k; i++)
      if (!used[i]) print "lint: note: lint.supp entry matches nothing now: " key[i] " " want[i]
    printf "lint: %d finding(s) not justified in scripts/lint.supp\n", bad
    exit bad > 0
  }' scripts/lint.supp - || rc=1
exit $rc
