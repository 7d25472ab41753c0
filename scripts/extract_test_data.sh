#!/usr/bin/env bash
# Extracts the third-party test meshes (CGAL data set, Debian package
# libcgal-demo) into data/meshes/ and converts two humanoids of Debian's
# assimp-testmodels to OFF there (scripts/convert_assimp_models.py).
# Idempotent; needs no network.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
ARCHIVE=/usr/share/doc/libcgal-dev/data.tar.gz
DEST="$ROOT/data/meshes"
if [ ! -f "$ARCHIVE" ]; then
  echo "extract_test_data.sh: $ARCHIVE is missing: apt-get install libcgal-demo" >&2
  exit 1
fi
mkdir -p "$DEST"
if [ ! -f "$DEST/.extracted" ] || [ "$ARCHIVE" -nt "$DEST/.extracted" ]; then
  tmp="$(mktemp -d)"
  trap 'rm -rf "$tmp"' EXIT
  tar -xzf "$ARCHIVE" -C "$tmp" --wildcards 'data/meshes/*.off'
  cp "$tmp"/data/meshes/*.off "$DEST/"
  touch "$DEST/.extracted"
fi
# meshes the skeleton fixtures in data/skeletons/ refer to (see docs/fixtures.md)
for m in man armadillo homer bunny00 camel cow bull diplodocus triceratops \
         elephant refined_elephant elk eight; do
  if [ ! -f "$DEST/$m.off" ]; then
    echo "extract_test_data.sh: fixture mesh $m.off missing from $ARCHIVE" >&2
    exit 1
  fi
done
/usr/bin/python3 "$ROOT/scripts/convert_assimp_models.py" "$DEST"
echo "extract_test_data.sh: $(ls "$DEST"/*.off | wc -l) meshes in $DEST"
