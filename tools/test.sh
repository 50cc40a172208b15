#!/usr/bin/env bash
# Builds (if needed) and runs the whole test suite: CTest over every GoogleTest binary.
#   bash tools/test.sh [extra ctest arguments, e.g. -L runtime]
set -euo pipefail
cd "$(dirname "$0")/.."
[ -f build/build.ninja ] || cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
ninja -C build -j "$(nproc)"
# The studio's browser tests need the web app's packages (as tools/setup.sh installs them).
web=tools/studio/web
if command -v npm >/dev/null && { [ ! -f $web/node_modules/.package-lock.json ] ||
    [ $web/package-lock.json -nt $web/node_modules/.package-lock.json ]; }; then
  (cd $web && npm ci --no-audit --no-fund --loglevel=error)
fi
# Pixar's USD, where tools/setup.sh installed it, for the USD export test.
[ -n "${HAIRGRAPH_USD_PYTHON:-}" ] || [ ! -x build/usd-venv/bin/python ] ||
  export HAIRGRAPH_USD_PYTHON="$PWD/build/usd-venv/bin/python"
ctest --test-dir build --output-on-failure -j "$(nproc)" "$@"
