#!/usr/bin/env bash
# Benchmarks: Google Benchmark (medians of 5 repetitions) and end-to-end command timings (median
# wall time of 5 runs, file read to file written), written as BENCHMARKS.md's current tables: a
# header with the machine, nproc, the commit and the date, one table per topic.
# Usage: bash scripts/bench.sh [OUT.md]   (builds the release preset first; default BENCHMARKS.md)
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-BENCHMARKS.md}"
cmake --preset release >/dev/null
cmake --build --preset release -j"$(nproc)" >/dev/null
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
B=./build/release/spraypath
median() { sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
timeit() {  # the median wall time in ms of 5 runs of "$@"
  for _ in 1 2 3 4 5; do
    s=$(date +%s%N); "$@" >/dev/null 2>&1; e=$(date +%s%N); echo $(((e - s) / 1000000))
  done | median
}
row() { echo "| $1 | $2 |" >>"$tmp/e2e.md"; }
: >"$tmp/e2e.md"
for pitch in 1 0.5; do
  $B synth door --yaw 30 --noise 0.1 --outliers 0.005 --pitch "$pitch" -o "$tmp/part_$pitch.ply" >/dev/null
  n=$($B info "$tmp/part_$pitch.ply" | awk '/^points/ {print $2}')
  $B plan "$tmp/part_$pitch.ply" -q -o "$tmp/plan.json" 2>/dev/null
  row "plan, door at $pitch mm pitch, 0.5 % outliers ($n points)" "$(timeit $B plan "$tmp/part_$pitch.ply" -q -o "$tmp/plan.json")"
  row "simulate, the same door and its tool path" "$(timeit $B simulate "$tmp/part_$pitch.ply" "$tmp/plan.json" -q)"
  row "plan --path-interval auto --simulate, the same door" "$(timeit $B plan "$tmp/part_$pitch.ply" --path-interval auto --simulate -q -o "$tmp/auto.json")"
  row "plan --optimise film --simulate, the same door" "$(timeit $B plan "$tmp/part_$pitch.ply" --optimise film --simulate -q -o "$tmp/film.json")"
  for f in rapid krl urscript fanuc-ls; do
    row "export --format $f, its tool path" "$(timeit $B export "$tmp/plan.json" --format $f -q -o "$tmp/prog_$f")"
  done
  $B simulate "$tmp/part_$pitch.ply" "$tmp/plan.json" -q -o "$tmp/film.ply"
  row "report --thickness, the same door" "$(timeit $B report "$tmp/part_$pitch.ply" "$tmp/plan.json" --thickness "$tmp/film.ply" -q -o "$tmp/report.html")"
  $B synth door --yaw 30 --noise 0.1 --background --pitch "$pitch" -o "$tmp/door_$pitch.ply" >/dev/null
  row "preprocess --background auto, door and belt at $pitch mm pitch" "$(timeit $B preprocess "$tmp/door_$pitch.ply" -o "$tmp/clean.ply" --background auto)"
done
$B synth box --rig top+sides --noise 0.1 --outliers 0.005 --yaw 17 -o "$tmp/box.ply" >/dev/null
row "plan, box seen by a rig of 3 sensors (top and 4 walls)" "$(timeit $B plan "$tmp/box.ply" -q -o "$tmp/box.json")"
row "plan --regions top, the same box (its top only)" "$(timeit $B plan "$tmp/box.ply" -q --regions top -o "$tmp/box_top.json")"
# Line mode: 8 doors (1 mm pitch) replayed from a file at 500 Hz; latency from each part's last
# profile to its tool path written, from the run's line_finished event.
$B synth-line -o "$tmp/doors.spf" --parts 8 --names door --side-by-side 0 >/dev/null
cat >"$tmp/line.json" <<JSON
{"source": {"type": "file", "path": "$tmp/doors.spf", "format": "binary"},
 "scan": {"sensor_height_mm": 600, "pitch_mm_per_frame": 1, "rate_hz": 500}, "output": {"folder": "$tmp/line"}}
JSON
$B line --config "$tmp/line.json" -q
lat=$(grep -o '"latency_ms":{[^}]*}' "$tmp/line/events.jsonl" | tail -1)
field() { grep -o "\"$1\":[0-9.]*" <<<"${2:-$lat}" | cut -d: -f2; }
# The same with a rig of three sensors (top and two at 45 deg from the sides), 8 parts with walls
# and 0.5 % outliers, one stream file per sensor replayed at 500 Hz: it keeps up where the run
# takes the stream's own time plus the last part's latency.
$B synth-line -o "$tmp/rig.spf" --rig top+sides --names box,tray,drawer_front,cylinder_up --parts 8 --outliers 0.005 \
  --side-by-side 0 --truth "$tmp/rig.json" -q
python3 - "$tmp" <<'PY'
import json, sys
tmp = sys.argv[1]
truth = json.load(open(f"{tmp}/rig.json"))
sensors = []
for s in truth["rig"]["sensors"]:
    s["source"] = {"type": "file", "path": s.pop("file"), "format": "binary"}
    sensors.append(s)
json.dump({"scan": {"pitch_mm_per_frame": 1, "rate_hz": 500, "sensors": sensors}, "output": {"folder": f"{tmp}/rigline"}},
          open(f"{tmp}/rigline.json", "w"))
print(truth["frames"], file=open(f"{tmp}/rigframes", "w"))
PY
# The Python module: the 300 k door of BM_PlanDoor/1 planned from a float64 numpy array.
$B synth door --yaw 30 --noise 0.1 -o "$tmp/door_py.ply" -q
py_plan=$(PYTHONPATH=build/release/python /usr/bin/python3 bench/bench_python.py "$tmp/door_py.ply" 5)
s=$(date +%s%N)
$B line --config "$tmp/rigline.json" -q
rig_run_s=$(awk -v a="$s" -v b="$(date +%s%N)" 'BEGIN {printf "%.2f", (b - a) / 1e9}')
rig_stream_s=$(awk '{printf "%.2f", $1 / 500}' "$tmp/rigframes")
rig_lat=$(grep -o '"latency_ms":{[^}]*}' "$tmp/rigline/events.jsonl" | tail -1)
{
  echo "# Benchmarks"
  echo
  echo "Current figures, written by \`bash scripts/bench.sh\` (release preset). Investigations and their"
  echo "stories are dated notes in [docs/benchmarks/](docs/benchmarks/). Compare figures only within one"
  echo "run: the same machine has measured the same row up to 60 % apart on one day."
  echo
  echo "| machine | \`nproc\` | commit | date |"
  echo "|---|---|---|---|"
  echo "| $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(free -g | awk '/^Mem/ {print $2}') GiB | $(nproc) | $(git rev-parse --short HEAD)$(git diff --quiet -- . ':!BENCHMARKS.md' || echo ' (with changes)') | $(date -u '+%Y-%m-%d %H:%M UTC') |"
  echo
  echo "## Stages (Google Benchmark, median of 5 repetitions)"
  echo
  echo "| benchmark | time | CPU |"
  echo "|---|---|---|"
  ./build/release/bench/spraypath_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true 2>/dev/null |
    awk '/_median/ {name=$1; sub(/_median$/, "", name); printf "| `%s` | %s %s | %s %s |\n", name, $2, $3, $4, $5}'
  echo
  echo "## Commands end to end (median wall time of 5 runs, ms)"
  echo
  echo "| command | ms |"
  echo "|---|---|"
  cat "$tmp/e2e.md"
  echo
  echo "## Line mode (8 doors at 1 mm pitch replayed at 500 Hz; from a part's last profile to its tool path written, ms)"
  echo
  echo "| parts | p50 | p99 | max |"
  echo "|---|---|---|---|"
  echo "| 8 | $(field p50) | $(field p99) | $(field max) |"
  echo
  echo "## Line mode with a rig (top and two side sensors, 8 parts with walls, 0.5 % outliers, replayed at 500 Hz)"
  echo
  echo "| parts | p50 ms | p99 ms | max ms | the stream, s | the run, s |"
  echo "|---|---|---|---|---|---|"
  echo "| 8 | $(field p50 "$rig_lat") | $(field p99 "$rig_lat") | $(field max "$rig_lat") | $rig_stream_s | $rig_run_s |"
  echo
  echo "## Python (\`spraypath.plan\` from a float64 numpy array: the door of \`BM_PlanDoor/1\` above, the array's one copy included)"
  echo
  echo "| what | median |"
  echo "|---|---|"
  echo "| PointCloud(points) + plan(), 300 k points | $py_plan |"
  echo
  echo "Line-mode soak (200 or 1000 parts with outliers, side by side, memory): \`bash scripts/soak.sh\`,"
  echo "its figures in the dated notes."
} >"$tmp/out.md"
mv "$tmp/out.md" "$out"
echo "bench: wrote $out"
