#!/usr/bin/env bash
# Fuzzes the native entry points (mesh OFF + skeleton JSON -> read, validate,
# skeleton, poly-pipe, quadrangulation at a tiny size) with libFuzzer and
# AddressSanitizer; harness: native/fuzz/, docs/robustness.md.
#
#   scripts/fuzz.sh [SECONDS]     # default 60 (the CI run); e.g. 3600 for a long run
#
# Seeds: small CGAL data-set meshes (data/meshes, extracted by setup) alone and
# paired with the skeleton fixtures (data/skeletons), plus the kept regression
# cases (native/fuzz/regressions). The corpus it grows stays in the build dir.
# Prints one summary line; exits non-zero if an input crashed, leaked or hung,
# leaving it under $FUZZ_BUILD_DIR/crashes/ (copy it to native/fuzz/regressions
# once fixed). Without clang++ it says so and exits 0.
#
# Environment: FUZZ_BUILD_DIR (default: build/fuzz), JOBS (default: 2).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
RUN_SECONDS="${1:-60}"
BUILD="${FUZZ_BUILD_DIR:-$ROOT/build/fuzz}"
JOBS="${JOBS:-2}"

if ! command -v clang++ >/dev/null; then
  echo "fuzz: skipped (clang++ is not installed; scripts/setup.sh installs it)"
  exit 0
fi

# -O1 with line tables only: instrumented CGAL code compiles several times
# faster than at -O2 -g and still runs fast enough to fuzz.
cmake -S "$ROOT" -B "$BUILD" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Fuzz \
  -DCMAKE_CXX_FLAGS_FUZZ="-O1 -gline-tables-only" \
  -DPOLYPIPE_BUILD_FUZZ=ON -DPOLYPIPE_BUILD_PYTHON=OFF -DPOLYPIPE_BUILD_TESTS=OFF \
  -DPOLYPIPE_BUILD_CLI=OFF >/dev/null
cmake --build "$BUILD" -j "$JOBS" --target polypipe_fuzz >/dev/null

SEEDS="$BUILD/seeds"
rm -rf "$SEEDS"
mkdir -p "$SEEDS" "$BUILD/corpus" "$BUILD/crashes"
SMALL_MESHES=(tetrahedron cube octahedron icosahedron ellipsoid larger_sphere eight cube_poly
              cube-shuffled tet-shuffled double-torus-example quads_to_stitch degtri_sliding
              mesh_with_border corner_poly P hedra_open)
for m in "${SMALL_MESHES[@]}"; do
  f="$ROOT/data/meshes/$m.off"
  [ -f "$f" ] || continue
  cp "$f" "$SEEDS/$m.off"
done
# Mesh + skeleton pairs: each fixture with its own mesh when that is small,
# and with the tetrahedron (for the skeleton reader and its errors).
for j in "$ROOT"/data/skeletons/*.json; do
  stem="$(basename "$j" .json)"
  for m in "$stem" tetrahedron; do
    f="$ROOT/data/meshes/$m.off"
    [ -f "$f" ] && [ "$(wc -c <"$f")" -lt 65536 ] || continue
    { cat "$f"; printf '\n=====\n'; cat "$j"; } >"$SEEDS/$m+$stem.seed"
  done
done

LOG="$BUILD/fuzz.log"
set +e
"$BUILD/native/fuzz/polypipe_fuzz" "$BUILD/corpus" "$SEEDS" "$ROOT/native/fuzz/regressions" \
  -max_total_time="$RUN_SECONDS" -timeout=30 -rss_limit_mb=2048 -max_len=65536 \
  -print_final_stats=1 -artifact_prefix="$BUILD/crashes/" >"$LOG" 2>&1
rc=$?
set -e
runs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$LOG" | tail -1)"
cov="$(grep -o 'cov: [0-9]*' "$LOG" | tail -1 | cut -d' ' -f2)"
corpus="$(ls "$BUILD/corpus" | wc -l)"
if [ "$rc" -ne 0 ]; then
  artifact="$(grep -o "$BUILD/crashes/[^ ]*" "$LOG" | tail -1)"
  grep -m1 -E "ERROR: (AddressSanitizer|libFuzzer)|SUMMARY|uncaught exception|deadly signal" "$LOG" || true
  echo "fuzz: FAILED after ${runs:-?} inputs (coverage ${cov:-?} edges): input kept at ${artifact:-$BUILD/crashes/}; log $LOG"
  exit 1
fi
echo "fuzz: ok, ${RUN_SECONDS} s, ${runs:-?} inputs, coverage ${cov:-?} edges, corpus ${corpus} inputs, no crash (log $LOG)"
