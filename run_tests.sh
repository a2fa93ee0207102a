#!/usr/bin/env bash
# Run every test: ./run_tests.sh [extra pytest arguments]
# Creates .venv (Python 3.11) when missing and reinstalls requirements.txt when it changed.
set -euo pipefail
cd "$(dirname "$0")"

VENV=.venv
STAMP="$VENV/.requirements.stamp"

if [ ! -x "$VENV/bin/python" ]; then
    python3.11 -m venv "$VENV"
fi
if [ ! -f "$STAMP" ] || [ requirements.txt -nt "$STAMP" ]; then
    "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r requirements.txt
    touch "$STAMP"
fi

exec "$VENV/bin/python" -m pytest -q tests blender_tests "$@"
