#!/usr/bin/env bash
# Run every test: ./run_tests.sh [extra pytest arguments]
# Creates .venv (Python 3.11) when missing and reinstalls requirements.txt when it changed;
# without arguments it then runs blender_tests/ under Blender 4.5 and 5.3 too
# (scripts/other_blenders.sh).
set -euo pipefail
cd "$(dirname "$0")"
source scripts/setup_venv.sh
.venv/bin/python -m pytest -q tests blender_tests "$@"
# The whole run (no arguments) also tests the add-on under the oldest maintained LTS and the
# newest Blender (OTHER_BLENDERS); a run narrowed by arguments does not.
if [ $# -eq 0 ]; then
    exec bash scripts/other_blenders.sh
fi
