#!/usr/bin/env bash
# Installs the Debian 12 packages felds needs (only those missing) and builds it in build/.
# Usage: scripts/setup.sh            (run from anywhere; needs root or sudo for apt-get)
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(build-essential cmake ninja-build pkg-config libgsl-dev libyaml-dev
          libplplot-dev plplot-driver-cairo libcmocka-dev fonts-dejavu-core jq
          libopenmpi-dev openmpi-bin libgmsh-dev libsuitesparse-dev valgrind
          libpng-dev libtiff-dev libavformat-dev libavcodec-dev libswscale-dev libavutil-dev libfftw3-dev
          libnlopt-dev chromium)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "felds setup: installing ${missing[*]}" >&2
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo ${FELDS_CMAKE_ARGS:-} >/dev/null
cmake --build build
