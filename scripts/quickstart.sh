#!/usr/bin/env bash
# Quick start: install what is missing, build the release tool, and run the main job on the
# bundled sample scan (a 600 × 500 mm cabinet door on the belt, scanned at 2 mm pitch).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake --preset release >/dev/null
cmake --build --preset release -j"$(nproc)"
mkdir -p out
./build/release/spraypath info samples/door_scan.ply
./build/release/spraypath plan samples/door_scan.ply --background auto --sor --optimise film --simulate \
  -o out/door.toolpath.json --csv out/door.toolpath.csv --png out/door_film.png --thickness out/door_film.ply \
  --format rapid --program out/door.mod --report out/door_report.html
echo "quickstart: tool path      out/door.toolpath.json (one row per waypoint in out/door.toolpath.csv)"
echo "quickstart: robot program  out/door.mod (ABB RAPID; spraypath export --format krl|urscript|fanuc-ls|poses-yaml|csv for others)"
echo "quickstart: report         out/door_report.html (open it in a browser: 3-D view, stages, film figures)"
echo "quickstart: film           out/door_film.png (top view) and out/door_film.ply (thickness property, um)"
