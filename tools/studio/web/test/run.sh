#!/bin/sh
# ctest's entry to the web app's tests: skips (exit 77) only when node (or, for the browser
# tests, Chromium) is absent.
#   sh tools/studio/web/test/run.sh BUILD_DIR          browser tests (playwright-core + Chromium)
#   sh tools/studio/web/test/run.sh BUILD_DIR unit     the stroke model alone (node)
web="$(cd "$(dirname "$0")/.." && pwd)"
build="$(cd "${1:?usage: run.sh BUILD_DIR [unit]}" && pwd)"
if ! command -v node >/dev/null 2>&1; then echo "SKIP: node is not installed"; exit 77; fi
if [ "$2" = unit ]; then cd "$web" && exec node --test test/strokes.test.mjs; fi
chromium="${CHROMIUM:-/usr/bin/chromium}"
if [ ! -x "$chromium" ]; then echo "SKIP: no Chromium at $chromium"; exit 77; fi
if [ ! -d "$web/node_modules/playwright-core" ] || [ ! -d "$web/node_modules/three" ]; then
  echo "error: $web/node_modules lacks playwright-core or three: run 'npm ci' there (tools/setup.sh does)" >&2
  exit 1
fi
export HAIRGRAPH_CLI="$build/bin/hairgraph" STUDIO_SHOTS="${STUDIO_SHOTS:-$build/studio-screenshots}"
cd "$web" && exec node --test --test-concurrency=1 test/browser.test.mjs
