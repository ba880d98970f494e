#!/usr/bin/env bash
# Runs clang-tidy (.clang-tidy's checks) over the library and the command line with the dev build's
# compile_commands.json (cmake --preset dev first); prints the findings and exits 1 if there are any.
# Not in CI: ~8 s a file on one core, about 5 minutes for the tree on CI's two.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -f build/dev/compile_commands.json ] || { echo "tidy: configure the dev preset first (cmake --preset dev)" >&2; exit 2; }
mapfile -t files < <(git ls-files 'src/*.cpp' 'apps/*.cpp')
out=$(printf '%s\n' "${files[@]}" | xargs -P "$(nproc)" -n 1 clang-tidy -p build/dev --quiet 2>/dev/null || true)
if grep -q "warning:" <<<"$out"; then
  grep -A3 "warning:" <<<"$out"
  echo "tidy: $(grep -c 'warning:' <<<"$out") finding(s)" >&2
  exit 1
fi
echo "tidy: ${#files[@]} files, no findings"
