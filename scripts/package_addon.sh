#!/usr/bin/env bash
# Build build/polypipe_blender.zip: folder polypipe_blender/ with the add-on's .py files, the 4.2+
# extension manifest and the compiled polypipe_native module from build/native/bindings/.
#
#   scripts/package_addon.sh [--build-dir DIR] [--out ZIP] [--allow-missing-native]
#
# --allow-missing-native packages without the .so (the add-on then reports the missing module; set
# POLYPIPE_NATIVE_DIR to load one from elsewhere). Install the zip with Edit > Preferences > Add-ons >
# Install (Blender 3.4-4.1) or Get Extensions > Install from Disk (4.2+).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="$ROOT/build"
OUT=""
ALLOW_MISSING=0
while [ $# -gt 0 ]; do
  case "$1" in
    --build-dir) BUILD_DIR="$(cd "$2" && pwd)"; shift 2 ;;
    --out) OUT="$2"; shift 2 ;;
    --allow-missing-native) ALLOW_MISSING=1; shift ;;
    -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
    *) echo "package_addon.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
OUT="${OUT:-$BUILD_DIR/polypipe_blender.zip}"
PYTHON="${PYTHON:-python3}"

shopt -s nullglob
SO=("$BUILD_DIR"/native/bindings/polypipe_native*.so "$BUILD_DIR"/native/bindings/polypipe_native*.pyd)
shopt -u nullglob
if [ ${#SO[@]} -eq 0 ]; then
  if [ "$ALLOW_MISSING" = 1 ]; then
    echo "package_addon.sh: warning: no compiled module in $BUILD_DIR/native/bindings; packaging without it" >&2
  else
    echo "package_addon.sh: no polypipe_native*.so in $BUILD_DIR/native/bindings." >&2
    echo "  Build it first: cmake -S $ROOT -B $BUILD_DIR -DPython_EXECUTABLE=/usr/bin/python3 && cmake --build $BUILD_DIR -j2" >&2
    echo "  (or pass --allow-missing-native)" >&2
    exit 1
  fi
elif [ ${#SO[@]} -gt 1 ]; then
  echo "package_addon.sh: several compiled modules found, using ${SO[0]}: ${SO[*]}" >&2
fi

mkdir -p "$(dirname "$OUT")"
"$PYTHON" - "$ROOT/addon" "$OUT" "${SO[@]}" <<'PY'
import os, sys, zipfile
src, out, sos = sys.argv[1], sys.argv[2], sys.argv[3:4]
files = sorted(f for f in os.listdir(src) if f.endswith(".py"))
files.append("blender_manifest.toml")
tmp = out + ".tmp"
with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
    for f in files:
        z.write(os.path.join(src, f), "polypipe_blender/" + f)
    for so in sos:
        z.write(so, "polypipe_blender/" + os.path.basename(so))
os.replace(tmp, out)
print("wrote %s (%s)" % (out, ", ".join(files + [os.path.basename(s) for s in sos])))
PY
