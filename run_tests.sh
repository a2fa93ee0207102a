#!/usr/bin/env bash
# Run every test: ./run_tests.sh [extra pytest arguments]
# Creates .venv (Python 3.11) when missing and reinstalls requirements.txt when it changed.
set -euo pipefail
cd "$(dirname "$0")"
source scripts/setup_venv.sh
exec .venv/bin/python -m pytest -q tests blender_tests "$@"
