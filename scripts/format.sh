#!/usr/bin/env bash
# Formats the C++ sources with .clang-format (clang-format 14, Debian's clang-format package);
# --check changes nothing and fails, naming the files, when one is not formatted (CI runs that).
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t files < <(git ls-files --cached --others --exclude-standard '*.cpp' '*.hpp')
if [ "${1:-}" = --check ]; then
  clang-format --dry-run -Werror "${files[@]}"
  echo "format: ${#files[@]} files formatted as .clang-format says"
else
  clang-format -i "${files[@]}"
fi
