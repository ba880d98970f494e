#!/usr/bin/env bash
# Line-mode soak run (not part of CI): PARTS mixed synthetic parts at 1 mm pitch on an 1800 mm
# belt, with realistic outliers and dropouts, streamed back to back over TCP on loopback at RATE frames/s by `spraypath replay` into
# `spraypath line`; then every part is checked against the stream's ground truth (none lost,
# merged or extra) and latency p50/p99 and memory are printed.
# Usage: bash scripts/soak.sh [PARTS=200] [RATE=500]   (builds the release preset first; needs
# ~12 bytes per sample of disk for the stream: ~2.3 GB for 200 parts, in $SOAK_DIR or a temp dir)
set -euo pipefail
cd "$(dirname "$0")/.."
parts=${1:-200}
rate=${2:-500}
cmake --preset release >/dev/null
cmake --build --preset release -j"$(nproc)" >/dev/null
B=./build/release/spraypath
work=${SOAK_DIR:-$(mktemp -d)}
mkdir -p "$work"
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs); work folder $work"
# What a real sensor sends: 0.5 % realistic outliers (reflections in the air round the parts,
# mixed pixels off the rims, specular blobs on the belt), a dropout of 3-10 frames inside 5 % of
# the parts and a few frame-counter jumps besides, 30 % of the parts side by side.
$B synth-line -o "$work/soak.spf" --truth "$work/truth.json" --parts "$parts" --seed 7 \
  --outliers 0.005 --dropout-parts 0.05 --side-by-side 0.3 \
  --drop-frames 5000-5004,40000-40010,90000-90002 | tail -2
port=$((40000 + RANDOM % 20000))
cat >"$work/soak.json" <<EOF
{"source": {"type": "tcp", "host": "127.0.0.1", "port": $port, "listen": true, "reconnect": false, "format": "binary"},
 "scan": {"sensor_height_mm": 600, "pitch_mm_per_frame": 1, "rate_hz": $rate},
 "output": {"folder": "$work/out", "program": {"format": "rapid"}}}
EOF
rm -rf "$work/out"
$B line --config "$work/soak.json" -q &
line_pid=$!
# Resident memory every 5 s while it runs.
(while kill -0 $line_pid 2>/dev/null; do
   awk -v t="$(date +%s)" '/VmRSS/ {print t, $2}' /proc/$line_pid/status 2>/dev/null || true
   sleep 5
 done) >"$work/rss.txt" &
start=$(date +%s)
$B replay "$work/soak.spf" --to 127.0.0.1:$port --rate "$rate"
wait $line_pid
echo "streamed and planned in $(($(date +%s) - start)) s"
awk 'NR == 1 {first = $2} {if ($2 > max) max = $2; last = $2} END {printf "VmRSS sampled every 5 s: first %.1f MB, last %.1f MB, max %.1f MB\n", first / 1024, last / 1024, max / 1024}' "$work/rss.txt"
./build/release/bench/spraypath_soak_check "$work/truth.json" "$work/out/events.jsonl"
