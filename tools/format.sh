#!/usr/bin/env bash
# Formats every C/C++ source git tracks with the checked-in .clang-format.
#   bash tools/format.sh           rewrite the files in place
#   bash tools/format.sh --check   list the files that differ; exit 1 if any (the style test)
set -euo pipefail
cd "$(dirname "$0")/.."
command -v clang-format >/dev/null || { echo "format.sh: clang-format is not installed" >&2; exit 2; }
mapfile -t files < <(git ls-files '*.h' '*.hpp' '*.cpp' '*.cc' ':!:**/third_party/**')
if [ "${1:-}" = "--check" ]; then
  bad=0
  for f in "${files[@]}"; do
    if ! clang-format --dry-run -Werror "$f" >/dev/null 2>&1; then
      echo "not formatted: $f (bash tools/format.sh fixes it)"
      bad=1
    fi
  done
  exit "$bad"
fi
clang-format -i "${files[@]}"
