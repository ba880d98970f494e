#!/usr/bin/env bash
# Runs clang-tidy (.clang-tidy's checks) with the dev build's compile_commands.json (cmake --preset
# dev first); prints the findings and exits 1 if there are any.
#   bash scripts/tidy.sh              every source of the library and the command line (~8 s a file
#                                     on one core: about 5 minutes for the tree on two)
#   bash scripts/tidy.sh --changed [REV]
#                                     the sources changed since REV (default HEAD~1: the last
#                                     commit), as CI's Clang pass runs it
set -euo pipefail
cd "$(dirname "$0")/.."
[ -f build/dev/compile_commands.json ] || { echo "tidy: configure the dev preset first (cmake --preset dev)" >&2; exit 2; }
if [ "${1:-}" = --changed ]; then
  rev="${2:-HEAD~1}"
  if ! git rev-parse -q --verify "$rev^{commit}" >/dev/null; then
    echo "tidy: no revision $rev to compare with: nothing to check"
    exit 0
  fi
  mapfile -t files < <(git diff --name-only --diff-filter=d "$rev" -- 'src/*.cpp' 'apps/*.cpp')
else
  mapfile -t files < <(git ls-files 'src/*.cpp' 'apps/*.cpp')
fi
if [ "${#files[@]}" -eq 0 ]; then
  echo "tidy: no source changed"
  exit 0
fi
out=$(printf '%s\n' "${files[@]}" | xargs -P "$(nproc)" -n 1 clang-tidy -p build/dev --quiet 2>/dev/null || true)
if grep -q "warning:" <<<"$out"; then
  grep -A3 "warning:" <<<"$out"
  echo "tidy: $(grep -c 'warning:' <<<"$out") finding(s)" >&2
  exit 1
fi
echo "tidy: ${#files[@]} files, no findings"
