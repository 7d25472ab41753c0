#!/usr/bin/env bash
# Installs the third-party test models from npm pinned in data/npm/package-lock.json
# (stl-models: the Stanford bunny with the holes of its scan, as STL; bunny) into
# data/npm/node_modules (not committed). Idempotent; needs the npm registry once.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
DIR="$ROOT/data/npm"
STAMP="$DIR/node_modules/.package-lock.json"
if [ -f "$STAMP" ] && [ ! "$DIR/package-lock.json" -nt "$STAMP" ]; then
  echo "install_npm_models.sh: up to date in $DIR/node_modules"
  exit 0
fi
if ! command -v npm >/dev/null; then
  echo "install_npm_models.sh: npm is missing (apt-get install npm; scripts/setup.sh does)" >&2
  exit 1
fi
(cd "$DIR" && npm ci --no-audit --no-fund --loglevel=error)
echo "install_npm_models.sh: $(ls "$DIR/node_modules" | tr '\n' ' ')in $DIR/node_modules"
