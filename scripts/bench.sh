#!/usr/bin/env bash
# PolyPipe and Blender's QuadriFlow side by side on the CGAL models, and PolyPipe's scaling to a million
# triangles (issue #5), in one background Blender session: writes docs/benchmarks-quadriflow.md.
#
#   scripts/bench.sh [--quick] [--models M ...] [--quads N ...] [--samples K] [--out FILE]
#
# --quick: two small models at 2,000 quads, scaling to 100k triangles, written to out/bench/ (a check that
# the machinery works, a couple of minutes). All options: scripts/bench_quadriflow.py --help (in Blender).
# Packages the add-on from BUILD_DIR (default: build) and installs it into a throw-away Blender user
# config. Environment: BLENDER (default: blender), BUILD_DIR. Not part of the test suite; asserts nothing.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BLENDER="${BLENDER:-blender}"
BUILD_DIR="${BUILD_DIR:-$ROOT/build}"
ZIP="$BUILD_DIR/polypipe_blender.zip"
"$ROOT/scripts/package_addon.sh" --build-dir "$BUILD_DIR" --out "$ZIP"

# shellcheck source=scripts/blender_sandbox.sh
. "$ROOT/scripts/blender_sandbox.sh"
blender_sandbox polypipe-bench POLYPIPE_DEMO_SANDBOX

cd "$ROOT"
"$BLENDER" -b --factory-startup --python-exit-code 1 --python "$ROOT/scripts/bench_quadriflow.py" -- \
  --zip "$ZIP" "$@"
