#!/usr/bin/env bash
# Builds and runs the whole test suite. Argument: the CMake preset (dev by default; asan for the
# AddressSanitizer + UndefinedBehaviorSanitizer build, with Clang, which also checks the formatting
# and runs the seeded fuzz targets).
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-dev}"
if [ "$preset" = asan ]; then bash scripts/setup.sh --browser --clang && bash scripts/format.sh --check; else bash scripts/setup.sh --browser; fi
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset" -j"$(nproc)"
ctest --preset "$preset" -j"$(nproc)"
