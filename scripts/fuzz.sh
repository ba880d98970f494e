#!/usr/bin/env bash
# Fuzzing by the hour: builds every libFuzzer target instrumented for coverage (Clang, ASan + UBSan,
# build/fuzz), runs each for SECONDS (default 1200) two at a time, each from its seeds in
# fuzz/corpus/<target>/ growing its own corpus in build/fuzz/grown/<target>/, then minimises the
# seeds and what was found into fuzz/corpus/<target>/ (libFuzzer -merge=1) and prints, per
# target, its executions and its coverage (libFuzzer's cov: edges, ft: features). A crash is kept
# as a regression seed in fuzz/corpus/<target>/ (crash-*, leak-*, timeout-*, oom-*) and the script exits 1, naming it: fix
# the bug, then the seed stays, and CTest's fuzz runs replay it.
# Usage: bash scripts/fuzz.sh [SECONDS] [TARGET...]   (after scripts/setup.sh --clang)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-1200}"
shift || true
build=build/fuzz
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DSPRAYPATH_BUILD_FUZZERS=ON -DSPRAYPATH_FUZZ_INSTRUMENT=ON -DSPRAYPATH_BUILD_TESTS=OFF \
  -DSPRAYPATH_BUILD_BENCHMARKS=OFF -DSPRAYPATH_BUILD_PYTHON=OFF -DSPRAYPATH_BUILD_REPORT=OFF >/dev/null
targets=("$@")
if ((${#targets[@]} == 0)); then
  mapfile -t targets < <(ls fuzz/corpus)
fi
cmake --build "$build" -j"$(nproc)" --target "${targets[@]/#/fuzz_}" >/dev/null
run() {  # one target for $seconds: its log in build/fuzz/logs/<target>.log
  local t=$1
  rm -rf "$build/crashes/$t"  # this run's findings only
  mkdir -p "$build/grown/$t" "$build/logs" "$build/crashes/$t"
  "$build/fuzz/fuzz_$t" "$build/grown/$t" "fuzz/corpus/$t" -max_total_time="$seconds" -max_len=8192 -timeout=10 \
    -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$build/crashes/$t/" >"$build/logs/$t.log" 2>&1 || true
}
export -f run
export build seconds
printf '%s\n' "${targets[@]}" | xargs -P 2 -I{} bash -c 'run {}'
status=0
printf '| target | executions | cov | ft | corpus before | after |\n|---|---|---|---|---|---|\n'
for t in "${targets[@]}"; do
  log="$build/logs/$t.log"
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  last=$(grep -E '^#[0-9]+' "$log" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' <<<"$last" | grep -o '[0-9]*' || echo "?")
  ft=$(grep -o 'ft: [0-9]*' <<<"$last" | grep -o '[0-9]*' || echo "?")
  before=$(ls "fuzz/corpus/$t" | wc -l)
  # The seeds and everything found, minimised into a fresh folder that replaces the seeds.
  rm -rf "$build/merged/$t" && mkdir -p "$build/merged/$t"
  "$build/fuzz/fuzz_$t" -merge=1 -max_len=8192 -timeout=10 "$build/merged/$t" "fuzz/corpus/$t" "$build/grown/$t" \
    >"$build/logs/$t.merge.log" 2>&1 || true
  if compgen -G "$build/merged/$t/*" >/dev/null; then
    find "fuzz/corpus/$t" -maxdepth 1 -type f ! -name 'crash-*' ! -name 'leak-*' ! -name 'timeout-*' ! -name 'oom-*' -delete
    cp "$build/merged/$t"/* "fuzz/corpus/$t/"
  fi
  for c in "$build/crashes/$t"/*; do
    [ -e "$c" ] || continue
    cp "$c" "fuzz/corpus/$t/"  # libFuzzer names it crash-<sha1> (or leak-, timeout-, oom-)
    echo "fuzz: $t: $(basename "$c") kept as fuzz/corpus/$t/$(basename "$c") (see $log)" >&2
    status=1
  done
  printf '| %s | %s | %s | %s | %s | %s |\n' "$t" "$execs" "$cov" "$ft" "$before" "$(ls "fuzz/corpus/$t" | wc -l)"
done
exit $status
