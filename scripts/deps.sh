#!/bin/sh
# Installs every Debian package that building and testing anim-bake needs, when missing.
# Safe to run again: it installs nothing when everything is present.
set -eu

PACKAGES="
build-essential pkg-config g++ clang-14 libclang-rt-14-dev
libassimp-dev libpugixml-dev libbullet-dev libcglm-dev
libosmesa6-dev libgl-dev libopenexr-dev libstb-dev
libcmocka-dev assimp-testmodels assimp-utils openexr mandoc python3 time
cppcheck clang-tidy-14
"

missing=""
for p in $PACKAGES; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing="$missing $p"
done

if [ -z "$missing" ]; then
  echo "deps: all packages present"
  exit 0
fi

echo "deps: installing:$missing"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO=sudo
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
# shellcheck disable=SC2086
$SUDO apt-get install -y -qq --no-install-recommends $missing
