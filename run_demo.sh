#!/usr/bin/env bash
# The main job on the bundled example: ./run_demo.sh [mesh file] [output folder]
# Sets up .venv, abstracts the mesh with the bundled model and writes JSON, GLB and a PNG
# (input beside result) into the output folder (default: out/).
set -euo pipefail
cd "$(dirname "$0")"
source scripts/setup_venv.sh
MESH=${1:-examples/chair.obj}
OUT=${2:-out}
mkdir -p "$OUT"
NAME=$(basename "${MESH%.*}")
exec .venv/bin/python -m primitive_anything_addon abstract "$MESH" -o "$OUT/$NAME.json" --glb "$OUT/$NAME.glb" --png "$OUT/$NAME.png"
