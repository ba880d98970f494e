#!/usr/bin/env bash
# Benchmarks: Google Benchmark (medians of 5) and end-to-end command timings (median of 5 runs).
# Usage: bash scripts/bench.sh   (builds the release preset first)
set -euo pipefail
cd "$(dirname "$0")/.."
cmake --preset release >/dev/null
cmake --build --preset release -j"$(nproc)" >/dev/null
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
./build/release/bench/spraypath_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true \
  2>/dev/null | grep -E '_median|^Benchmark'
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
B=./build/release/spraypath
median() { sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
timeit() {  # prints the median wall time in ms of 5 runs of "$@"
  for _ in 1 2 3 4 5; do
    s=$(date +%s%N); "$@" >/dev/null; e=$(date +%s%N); echo $(((e - s) / 1000000))
  done | median
}
for pitch in 1 0.5; do
  $B synth door --yaw 30 --noise 0.1 --pitch "$pitch" -o "$tmp/part_$pitch.ply" >/dev/null
  n=$($B info "$tmp/part_$pitch.ply" | awk '/^points/ {print $2}')
  echo "e2e plan, door at $pitch mm pitch ($n points, file read to file written): $(timeit $B plan "$tmp/part_$pitch.ply" -q -o "$tmp/plan.json") ms"
  $B plan "$tmp/part_$pitch.ply" -o "$tmp/plan.json" | grep -vE '^(stage|total|[0-9]+ passes)' | sed 's/^/  stages (one run): /'
  echo "e2e simulate, door at $pitch mm pitch, full path (tool path and scan read, film, figures): $(timeit $B simulate "$tmp/part_$pitch.ply" "$tmp/plan.json" -q) ms"
  $B simulate "$tmp/part_$pitch.ply" "$tmp/plan.json" | grep -E '^(coating|film thickness|surface|interior)' | sed 's/^/  simulate (one run): /'
  echo "e2e plan --path-interval auto --simulate, door at $pitch mm pitch: $(timeit $B plan "$tmp/part_$pitch.ply" --path-interval auto --simulate -q -o "$tmp/auto.json") ms"
  for f in rapid krl urscript fanuc-ls poses-yaml csv; do
    echo "e2e export --format $f, door at $pitch mm pitch: $(timeit $B export "$tmp/plan.json" --format $f -q -o "$tmp/prog_$f") ms"
  done
  $B simulate "$tmp/part_$pitch.ply" "$tmp/plan.json" -q -o "$tmp/film.ply"
  echo "e2e report --thickness, door at $pitch mm pitch: $(timeit $B report "$tmp/part_$pitch.ply" "$tmp/plan.json" --thickness "$tmp/film.ply" -q -o "$tmp/report.html") ms, $(stat -c %s "$tmp/report.html") bytes"
  $B synth door --yaw 30 --noise 0.1 --background --pitch "$pitch" -o "$tmp/door_$pitch.ply" >/dev/null
  n=$($B info "$tmp/door_$pitch.ply" | awk '/^points/ {print $2}')
  echo "e2e preprocess --background auto, door at $pitch mm pitch ($n points): $(timeit $B preprocess "$tmp/door_$pitch.ply" -o "$tmp/clean.ply" --background auto) ms"
  echo "e2e synth door, $pitch mm pitch: $(timeit $B synth door --yaw 30 --noise 0.1 --background --pitch "$pitch" -o "$tmp/s.ply") ms"
done
# Line mode: 8 doors (1 mm pitch, 1,801 samples a frame) replayed from a file at 500 Hz; latency
# from each part's last profile to its tool path written, from the run's line_finished event.
$B synth-line -o "$tmp/doors.spf" --parts 8 --names door --side-by-side 0 >/dev/null
cat >"$tmp/line.json" <<JSON
{"source": {"type": "file", "path": "$tmp/doors.spf", "format": "binary"},
 "scan": {"sensor_height_mm": 600, "pitch_mm_per_frame": 1, "rate_hz": 500}, "output": {"folder": "$tmp/line"}}
JSON
$B line --config "$tmp/line.json" -q
echo "e2e line, 8 doors at 1 mm pitch replayed at 500 Hz: $(grep -o '"latency_ms":{[^}]*}' "$tmp/line/events.jsonl" | tail -1)"
echo "  plan ms per part: $(grep '"part_planned"' "$tmp/line/events.jsonl" | grep -o '"ms":[0-9.]*' | cut -d: -f2 | xargs)"
