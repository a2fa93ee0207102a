#!/usr/bin/env bash
# The add-on's tests (blender_tests/) again under other Blender releases than .venv's 5.0.1:
# by default the oldest LTS still maintained (4.5, Python 3.11, NumPy 1.26) and the newest
# release (5.3, Python 3.13, NumPy 2.5), each in its own .venv-blender-<version>.
#
#   bash scripts/other_blenders.sh                    # both, as ./run_tests.sh does
#   OTHER_BLENDERS="5.2.6" bash scripts/other_blenders.sh -x
#   OTHER_BLENDERS= ./run_tests.sh                    # none
#
# The tests export their tiny model with .venv's torch, so .venv must exist (run_tests.sh
# makes it first).  A Blender whose Python is not on this machine is reported and skipped.
set -euo pipefail
cd "$(dirname "$0")/.."
OTHER_BLENDERS=${OTHER_BLENDERS-"4.5.18 5.3.1"}
PYTEST_PIN=pytest==9.2.0

# "<Python> <NumPy pin>" of a release: 4.x and 5.0 embed Python 3.11 with NumPy 1.26, 5.1 and
# later Python 3.13 with a NumPy 2 (the bpy wheels pin no NumPy)
python_and_numpy() {
    case "$1" in 4.*|5.0.*) echo "3.11 numpy==1.26.4" ;; *) echo "3.13 numpy==2.5.5" ;; esac
}

find_python() {
    local v=$1 p
    for p in "python$v" "$HOME"/.pyenv/versions/"$v"*/bin/"python$v"; do
        # run it: a pyenv shim is on PATH whether or not it has a Python behind it
        if "$p" -c "" >/dev/null 2>&1; then command -v "$p"; return; fi
    done
}

status=0
for version in $OTHER_BLENDERS; do
    venv=".venv-blender-$version"
    read -r python numpy <<< "$(python_and_numpy "$version")"
    want="bpy==$version $numpy $PYTEST_PIN"
    if [ ! -x "$venv/bin/python" ]; then
        py=$(find_python "$python")
        if [ -z "$py" ]; then
            echo "== Blender $version: SKIPPED, no Python $python on this machine"
            continue
        fi
        "$py" -m venv "$venv"
    fi
    if [ "$(cat "$venv/.stamp" 2>/dev/null)" != "$want" ]; then
        # shellcheck disable=SC2086
        "$venv/bin/python" -m pip install --quiet --disable-pip-version-check $want
        echo "$want" > "$venv/.stamp"
    fi
    echo "== Blender $version ($("$venv/bin/python" -c 'import bpy, numpy, sys; print("bpy", bpy.app.version_string, "Python", sys.version.split()[0], "NumPy", numpy.__version__)'))"
    "$venv/bin/python" -m pytest -q -p no:cacheprovider blender_tests "$@" || status=1
done
exit $status
