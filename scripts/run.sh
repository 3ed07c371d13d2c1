#!/usr/bin/env bash
# Set up a virtual environment with bpy and pytest from PyPI (once), then run a job in it.
#   bash scripts/run.sh movie [render_movie options]   the main job: the default movie
#   bash scripts/run.sh test  [pytest options]         the test suite
#   bash scripts/run.sh build                          the extension zip, in dist/
# QD_REQUIREMENTS picks another pinned toolchain (requirements-bpy4.2.txt: Blender 4.2 LTS);
# each requirements file gets a virtual environment of its own.
set -euo pipefail
cd "$(dirname "$0")/.."

job=${1:-}
shift || true
requirements=${QD_REQUIREMENTS:-requirements.txt}
python=${QD_PYTHON:-python3}
name=$(basename "$requirements" .txt)
venv=.venv${name#requirements}
stamp="$venv/.installed-$(sha1sum "$requirements" | cut -c1-12)"

if [ ! -e "$stamp" ]; then
    echo "setting up $venv from $requirements (bpy is about 800 MB)..." >&2
    "$python" -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet --upgrade pip
    "$venv/bin/python" -m pip install --quiet -r "$requirements"
    touch "$stamp"
fi

case "$job" in
    movie) exec "$venv/bin/python" scripts/render_movie.py "$@" ;;
    test) exec "$venv/bin/python" -m pytest "$@" ;;
    build) exec "$venv/bin/python" scripts/build_extension.py "$@" ;;
    *) echo "usage: bash scripts/run.sh movie|test|build [options]" >&2; exit 2 ;;
esac
