#!/usr/bin/env bash
# Builds and runs the whole test suite. Argument: the CMake preset (dev by default; asan for the
# AddressSanitizer + UndefinedBehaviorSanitizer build, with Clang, which also checks the formatting,
# runs clang-tidy on the sources the last commit touched (with the dev build's compile commands,
# configured here when missing) and runs the seeded fuzz targets).
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-dev}"
if [ "$preset" = asan ]; then
  bash scripts/setup.sh --browser --clang && bash scripts/format.sh --check
  [ -f build/dev/compile_commands.json ] || cmake --preset dev >/dev/null
  bash scripts/tidy.sh --changed
else
  bash scripts/setup.sh --browser
fi
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset" -j"$(nproc)"
ctest --preset "$preset" -j"$(nproc)"
