#!/usr/bin/env bash
# Sets everything up, then runs every test: the C++ suite (ctest) and the
# background-Blender suite. Exits non-zero if any test fails.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-$ROOT/build}"
"$ROOT/scripts/setup.sh"
status=0
(cd "$BUILD_DIR" && ctest --output-on-failure -j "$(nproc)") || status=1
BUILD_DIR="$BUILD_DIR" "$ROOT/scripts/run_blender_tests.sh" --zip "$BUILD_DIR/polypipe_blender.zip" || status=1
exit $status
