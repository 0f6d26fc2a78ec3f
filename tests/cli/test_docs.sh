#!/bin/sh
# Every command in the table has --help, a lint-clean man page and a README
# line; anim-bake(1) lists it.
. tests/cli/lib.sh
cmds=$(grep -oE '^ *\{"[a-z][a-z-]*", *cmd_' "$AB_ROOT/cmd/main.c" | sed -E 's/^ *\{"([^"]*)".*/\1/')
check "the command table is not empty" [ -n "$cmds" ]
for c in $cmds; do
  page="$AB_ROOT/man/anim-bake-$c.1"
  check "$c has a man page" [ -f "$page" ]
  if command -v mandoc > /dev/null 2>&1; then
    run mandoc -Tlint -W warning "$page"
    check "$c man page is lint clean" [ "$RC" -eq 0 -a -z "$OUT$ERR" ]
  else
    skip_test "$c man page lint" "mandoc is not installed"
  fi
  check "$c is in the README" grep -q "anim-bake $c " "$AB_ROOT/README.md"
  check "anim-bake(1) lists $c" grep -q "anim-bake-$c 1" "$AB_ROOT/man/anim-bake.1"
  expect_exit 0 "$c --help" ab "$c" --help
done
for page in "$AB_ROOT/man/anim-bake.1" "$AB_ROOT/man/anim-bake-formats.5"; do
  run mandoc -Tlint -W warning "$page"
  check "$(basename "$page") is lint clean" [ "$RC" -eq 0 -a -z "$OUT$ERR" ]
done
expect_exit 2 "no command: usage, exit 2" ab
expect_exit 2 "unknown command: exit 2" ab frobnicate
expect_exit 0 "--version" ab --version
