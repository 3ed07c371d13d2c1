#!/usr/bin/env bash
# Set up a virtual environment with bpy and pytest from PyPI (once), then run a job in it.
#   bash scripts/run.sh movie [render_movie options]   the main job: the default movie
#   bash scripts/run.sh test  [pytest options]         the test suite
# QD_BPY picks another bpy (for example QD_BPY=4.2.23); it gets a virtual environment of its own.
set -euo pipefail
cd "$(dirname "$0")/.."

job=${1:-}
shift || true
bpy_version=${QD_BPY:-}
python=${QD_PYTHON:-python3}
venv=.venv${bpy_version:+-bpy$bpy_version}

if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c "import bpy, pytest" >/dev/null 2>&1; then
    echo "setting up $venv (bpy ${bpy_version:-from requirements.txt}, about 800 MB)..." >&2
    "$python" -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet --upgrade pip
    if [ -n "$bpy_version" ]; then
        "$venv/bin/python" -m pip install --quiet "bpy==$bpy_version" "$(grep '^pytest' requirements.txt)"
    else
        "$venv/bin/python" -m pip install --quiet -r requirements.txt
    fi
fi

case "$job" in
    movie) exec "$venv/bin/python" scripts/hold_k_table.py "$@" ;;
    test) exec "$venv/bin/python" -m pytest "$@" ;;
    *) echo "usage: bash scripts/run.sh movie|test [options]" >&2; exit 2 ;;
esac
