#!/usr/bin/env bash
# Builds and runs the whole test suite. Argument: the CMake preset (dev by default; asan for the
# AddressSanitizer + UndefinedBehaviorSanitizer build).
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-dev}"
bash scripts/setup.sh --browser
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset" -j"$(nproc)"
ctest --preset "$preset" -j"$(nproc)"
