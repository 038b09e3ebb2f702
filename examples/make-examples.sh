#!/usr/bin/env bash
# Regenerates the bundled example molds (examples/pyramid.stl, examples/hemisphere.stl) with
# `thermoform example-mold`; dimensions are documented in examples/README.md.
# Usage: examples/make-examples.sh [BUILD_DIR]   (default: build; needs build/bin/thermoform)
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${1:-build}/bin/thermoform
if [[ ! -x "$BIN" ]]; then
  echo "make-examples.sh: $BIN not found; build first (bash scripts/setup) or pass the build folder" >&2
  exit 1
fi
"$BIN" example-mold pyramid --base-mm 100 --height-mm 40 --out examples/pyramid.stl
"$BIN" example-mold hemisphere --radius-mm 50 --segments 64 --rings 16 --out examples/hemisphere.stl
