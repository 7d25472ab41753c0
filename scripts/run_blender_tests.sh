#!/usr/bin/env bash
# Package the add-on and run blender_tests/ in background Blender, in a throw-away user config.
#
#   scripts/run_blender_tests.sh [--no-package] [--zip ZIP] [run.py options: -k PATTERN, -v]
#
# Environment: BLENDER (default: blender), POLYPIPE_NATIVE_DIR (optional: load polypipe_native from
# there instead of the copy in the zip), BUILD_DIR (default: build).
# The last line of output is "N passed, N failed[, N skipped]"; the exit code is non-zero on failure.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BLENDER="${BLENDER:-blender}"
BUILD_DIR="${BUILD_DIR:-$ROOT/build}"
ZIP="$BUILD_DIR/polypipe_blender.zip"
PACKAGE=1
ARGS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --no-package) PACKAGE=0; shift ;;
    --zip) ZIP="$2"; PACKAGE=0; shift 2 ;;
    *) ARGS+=("$1"); shift ;;
  esac
done

if [ "$PACKAGE" = 1 ]; then
  if compgen -G "$BUILD_DIR/native/bindings/polypipe_native*.so" >/dev/null; then
    "$ROOT/scripts/package_addon.sh" --build-dir "$BUILD_DIR" --out "$ZIP"
  else
    echo "run_blender_tests.sh: warning: native module not built; packaging without it" >&2
    mkdir -p "$BUILD_DIR"
    "$ROOT/scripts/package_addon.sh" --build-dir "$BUILD_DIR" --out "$ZIP" --allow-missing-native
  fi
fi

# shellcheck source=scripts/blender_sandbox.sh
. "$ROOT/scripts/blender_sandbox.sh"
blender_sandbox polypipe-blender-tests POLYPIPE_TEST_SANDBOX

cd "$ROOT"
set +e
"$BLENDER" -b --factory-startup --python-exit-code 1 --python "$ROOT/blender_tests/run.py" -- --zip "$ZIP" ${ARGS[@]+"${ARGS[@]}"}
rc=$?
set -e
exit $rc
