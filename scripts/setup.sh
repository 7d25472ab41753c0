#!/usr/bin/env bash
# Installs what is missing (Debian packages), extracts the third-party test
# meshes (CGAL data set, npm models), builds the native core, the command-line
# program and the Python module for Blender's Python, and packages the add-on.
#
#   scripts/setup.sh            # idempotent; safe to run again
#
# Environment: BUILD_DIR (default: build), JOBS (default: number of cores).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-$ROOT/build}"
JOBS="${JOBS:-$(nproc)}"

PACKAGES=(
  build-essential cmake git
  blender python3-dev python3-numpy
  libeigen3-dev libopenmesh-dev libcgal-dev libcgal-demo libtbb-dev nlohmann-json3-dev libsuitesparse-dev libmetis-dev liblbfgspp-dev
  pybind11-dev libgtest-dev libgmock-dev libbenchmark-dev
  assimp-testmodels assimp-utils zip xvfb xauth
  clang libclang-rt-14-dev
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# npm fetches the npm test models; any npm will do (Debian's, or a Node.js install's).
command -v npm >/dev/null || missing+=(npm)
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

"$ROOT/scripts/extract_test_data.sh"
"$ROOT/scripts/install_npm_models.sh"

# Blender runs Debian's /usr/bin/python3: build the module for exactly that.
cmake -S "$ROOT" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DPython_EXECUTABLE=/usr/bin/python3 >/dev/null
cmake --build "$BUILD_DIR" -j "$JOBS"
"$ROOT/scripts/package_addon.sh" --build-dir "$BUILD_DIR" --out "$BUILD_DIR/polypipe_blender.zip"
echo "setup: built $BUILD_DIR/native/cli/polypipe and $BUILD_DIR/polypipe_blender.zip"
