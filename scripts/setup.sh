#!/usr/bin/env bash
# Installs the Debian 12 packages spraypath builds with (the Python module's pybind11, numpy, pytest
# and matplotlib for its example among them), skipping those already present, and
# three.js for the HTML report from the npm registry (report/package-lock.json pins it).
# --browser also installs Debian's chromium, which the report's browser test drives headless;
# --clang installs Clang (14 on Debian 12) with its sanitizer runtimes, libFuzzer and OpenMP (the asan preset builds
# with it), and clang-format and clang-tidy (scripts/format.sh, scripts/tidy.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
packages=(cmake make g++ pkg-config libeigen3-dev libnanoflann-dev libcli11-dev nlohmann-json3-dev libfmt-dev
          liblzf-dev libpng-dev libgtest-dev libgmock-dev libbenchmark-dev
          pybind11-dev python3-dev python3-numpy python3-pytest python3-matplotlib)
command -v npm >/dev/null || packages+=(nodejs npm)
for flag in "$@"; do
  case "$flag" in
    --browser) packages+=(chromium) ;;
    --clang) packages+=(clang libclang-rt-dev libomp-dev clang-format clang-tidy) ;;
    *) echo "setup: unknown option $flag (--browser, --clang)" >&2; exit 2 ;;
  esac
done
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
if [ ! -f report/node_modules/three/build/three.module.min.js ]; then
  echo "setup: npm ci (three.js for the report)"
  (cd report && npm ci --no-audit --no-fund --loglevel=error)
fi
