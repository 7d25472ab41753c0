#!/usr/bin/env bash
# Sets everything up, then runs every test: the C++ suite (ctest), the
# background-Blender suite and a short fuzz run (FUZZ_SECONDS, default 60).
# Exits non-zero if any test fails.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-$ROOT/build}"
"$ROOT/scripts/setup.sh"
status=0
(cd "$BUILD_DIR" && ctest --output-on-failure -j "$(nproc)") || status=1
BUILD_DIR="$BUILD_DIR" "$ROOT/scripts/run_blender_tests.sh" --zip "$BUILD_DIR/polypipe_blender.zip" || status=1
# A one-minute libFuzzer run over the native entry points (docs/robustness.md).
FUZZ_BUILD_DIR="$BUILD_DIR/fuzz" "$ROOT/scripts/fuzz.sh" "${FUZZ_SECONDS:-60}" || status=1
exit $status
