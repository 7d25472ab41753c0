#!/usr/bin/env bash
# The main job, end to end, on a default example (CGAL's "man" mesh and the skeleton fixture for it):
#
#   scripts/demo.sh [--skip-setup] [--no-render] [--no-morph] [--mesh MESH] [--skeleton SKELETON.json] [--out DIR]
#
#  0. scripts/setup.sh (Debian packages, test data, native build, add-on zip) unless --skip-setup;
#  1. the command-line program: polypipe polypipe --mesh MESH --skeleton SKELETON --out DIR
#     (writes DIR/<model>.polypipe.obj and DIR/report.json);
#  2. background Blender with scripts/demo_blender.py in a throw-away user config (the packaged add-on is
#     installed and enabled there): imports the mesh and the skeleton, builds the poly-pipe, sets up the
#     viewport and saves DIR/<model>_polypipe.blend;
#  3. unless --no-render: scripts/render_views.py renders DIR/<model>_polypipe_{front,side,back}.png;
#  4. unless --no-morph: background Blender with scripts/demo_group.py: a compatible group of real models
#     (the humanoid group man, armadillo, homer, makehuman, irrlicht_human) quadrangulated with identical faces into a rigged morph object with a keyframed
#     sequence, saved as DIR/<group>_morph.blend; unless --no-render, scripts/render_group.py renders
#     DIR/<group>_morph_{skeleton,polypipe,quads,morph}.png and scripts/render_alignment.py moves a
#     poly-pipe vertex of every model onto the tip of its nose, runs the group again and renders
#     DIR/<group>_morph_alignment.png (before and after).
#
# Defaults: MESH=data/meshes/man.off, SKELETON=data/skeletons/man.json, DIR=out/demo.
# Environment: BLENDER (default: blender), BUILD_DIR (default: build).
# Prints "wrote <absolute path>" for every file written; exits non-zero on the first failure.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BLENDER="${BLENDER:-blender}"
BUILD_DIR="${BUILD_DIR:-$ROOT/build}"
MESH="$ROOT/data/meshes/man.off"
SKELETON="$ROOT/data/skeletons/man.json"
OUT="$ROOT/out/demo"
SETUP=1
RENDER=1
MORPH=1
while [ $# -gt 0 ]; do
  case "$1" in
    --skip-setup) SETUP=0; shift ;;
    --no-render) RENDER=0; shift ;;
    --no-morph) MORPH=0; shift ;;
    --mesh) MESH="$2"; shift 2 ;;
    --skeleton) SKELETON="$2"; shift 2 ;;
    --out) OUT="$2"; shift 2 ;;
    -h|--help) sed -n '2,22p' "$0"; exit 0 ;;
    *) echo "demo.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done

fail() { echo "demo.sh: FAILED: $*" >&2; exit 1; }
abspath() { (cd "$(dirname "$1")" && printf '%s/%s\n' "$(pwd)" "$(basename "$1")"); }

if [ "$SETUP" = 1 ]; then
  echo "demo.sh: scripts/setup.sh"
  BUILD_DIR="$BUILD_DIR" "$ROOT/scripts/setup.sh" || fail "scripts/setup.sh exited with $?"
fi

CLI="$BUILD_DIR/native/cli/polypipe"
ZIP="$BUILD_DIR/polypipe_blender.zip"
[ -x "$CLI" ] || fail "no $CLI (run scripts/setup.sh)"
[ -f "$ZIP" ] || fail "no $ZIP (run scripts/setup.sh)"
[ -f "$MESH" ] || fail "no mesh $MESH (scripts/setup.sh extracts CGAL's meshes into data/meshes/)"
[ -f "$SKELETON" ] || fail "no skeleton $SKELETON"
MESH="$(abspath "$MESH")"
SKELETON="$(abspath "$SKELETON")"
mkdir -p "$OUT"
OUT="$(cd "$OUT" && pwd)"

# 1. command-line program
echo "demo.sh: polypipe polypipe --mesh $MESH --skeleton $SKELETON --out $OUT"
CLI_LOG="$(mktemp "${TMPDIR:-/tmp}/polypipe-demo-cli.XXXXXX")"
set +e
"$CLI" polypipe --mesh "$MESH" --skeleton "$SKELETON" --out "$OUT" >"$CLI_LOG" 2>&1
rc=$?
set -e
tr '\r' '\n' <"$CLI_LOG" | grep -v -e '%' -e '^[[:space:]]*$' || true
CLI_FILES=()
mapfile -t CLI_FILES < <(sed -n 's/^wrote \([^ ]*\).*$/\1/p' "$CLI_LOG")
rm -f "$CLI_LOG"
[ $rc -eq 0 ] || fail "the polypipe command rejected $MESH with $SKELETON (exit $rc; message above)"
[ -f "$OUT/report.json" ] || fail "the polypipe command wrote no $OUT/report.json"

# 2. Blender, in a throw-away user config (as scripts/run_blender_tests.sh)
# shellcheck source=scripts/blender_sandbox.sh
. "$ROOT/scripts/blender_sandbox.sh"
blender_sandbox polypipe-demo POLYPIPE_DEMO_SANDBOX

LOG="$SANDBOX/demo_blender.log"

# blender_step SCRIPT [BLEND] -- ARGS: run scripts/SCRIPT in background Blender (on BLEND if given) with
# ARGS, log in $LOG; on failure print the log and stop.
blender_step() {
  local script="$1"; shift
  local blend=()
  if [ "$1" != "--" ]; then blend=("$1"); shift; fi
  shift
  echo "demo.sh: $BLENDER -b --factory-startup ${blend[*]+${blend[*]} }--python scripts/$script"
  set +e
  "$BLENDER" -b --factory-startup ${blend[@]+"${blend[@]}"} --python-exit-code 1 --python "$ROOT/scripts/$script" -- \
    "$@" >"$LOG" 2>&1
  local rc=$?
  set -e
  grep -E '^(demo_[a-z]*\.py:|render_alignment\.py:|Info: PolyPipe|Error|Traceback|  )' "$LOG" || true
  [ $rc -eq 0 ] || { echo "--- full Blender log: ---" >&2; cat "$LOG" >&2; fail "$script exited with $rc"; }
}
written() { sed -n "s/^wrote \(.*\.$1\)\$/\1/p" "$LOG"; }

blender_step demo_blender.py -- --zip "$ZIP" --mesh "$MESH" --skeleton "$SKELETON" --out "$OUT"
BLEND="$(written blend | tail -1)"
[ -n "$BLEND" ] && [ -f "$BLEND" ] || fail "demo_blender.py reported no .blend"

# 3. pictures
PNGS=()
if [ "$RENDER" = 1 ]; then
  blender_step render_views.py "$BLEND" -- --out "$OUT"
  mapfile -t PNGS < <(written png)
  [ ${#PNGS[@]} -gt 0 ] || fail "render_views.py reported no pictures"
fi

# 4. a compatible group into a morph object
MORPH_FILES=()
if [ "$MORPH" = 1 ]; then
  blender_step demo_group.py -- --zip "$ZIP" --out "$OUT"
  MORPH_BLEND="$(written blend | tail -1)"
  [ -n "$MORPH_BLEND" ] && [ -f "$MORPH_BLEND" ] || fail "demo_group.py reported no .blend"
  MORPH_FILES+=("$MORPH_BLEND")
  if [ "$RENDER" = 1 ]; then
    blender_step render_group.py "$MORPH_BLEND" -- --out "$OUT"
    mapfile -t -O "${#MORPH_FILES[@]}" MORPH_FILES < <(written png)
    # the humanoids face -y: their noses
    blender_step render_alignment.py -- --zip "$ZIP" --blend "$MORPH_BLEND" --out "$OUT" --toward=-y
    mapfile -t -O "${#MORPH_FILES[@]}" MORPH_FILES < <(written png)
  fi
fi

echo "demo.sh: done"
for f in ${CLI_FILES[@]+"${CLI_FILES[@]}"} "$BLEND" ${PNGS[@]+"${PNGS[@]}"} ${MORPH_FILES[@]+"${MORPH_FILES[@]}"}; do
  [ -f "$f" ] || fail "$f is missing"
  echo "wrote $(abspath "$f")"
done
exit 0
