#!/usr/bin/env bash
# Installs the Debian 12 packages spraypath builds with, skipping those already present.
set -euo pipefail
packages=(cmake make g++ pkg-config libeigen3-dev libnanoflann-dev libcli11-dev nlohmann-json3-dev libfmt-dev
          liblzf-dev libpng-dev libgtest-dev libgmock-dev libbenchmark-dev)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO=sudo
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
