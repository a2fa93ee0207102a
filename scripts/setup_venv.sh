#!/usr/bin/env bash
# Create .venv (Python 3.11) when missing and (re)install requirements.txt when it changed.
# Sourced by run_tests.sh and run_demo.sh.
set -euo pipefail
VENV=.venv
STAMP="$VENV/.requirements.stamp"
if [ ! -x "$VENV/bin/python" ]; then
    python3.11 -m venv "$VENV"
fi
if [ ! -f "$STAMP" ] || [ requirements.txt -nt "$STAMP" ]; then
    "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r requirements.txt
    touch "$STAMP"
fi
