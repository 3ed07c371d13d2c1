#!/usr/bin/env bash
# Set up a virtual environment with bpy and pytest from PyPI (once), then run a job in it.
#   bash scripts/run.sh movie [render_movie options]   the main job: the default movie
#   bash scripts/run.sh test  [pytest options]         the test suite, a worker process a core
#   bash scripts/run.sh build                          the extension zip, in dist/
#   bash scripts/run.sh lint                           ruff: lint and format check
#   bash scripts/run.sh typecheck                      mypy on the floors without bpy (pyproject.toml)
# QD_REQUIREMENTS picks another pinned toolchain (requirements-bpy4.2.txt: Blender 4.2 LTS,
# requirements-bpy5.3.txt: Blender 5.3...); each requirements file gets a virtual environment
# of its own, made with the Python its first line names ("# python: 3.13"), found on PATH or
# through pyenv. Every environment also gets farm-requirements.txt: Open Job Description's
# runner and model, which the render-farm tests run and check the job bundle with.
# `movie` runs in the caller's folder, so that its paths (--out, --narration, --audio...) are the
# caller's; the rest run in the repository.
set -euo pipefail
caller=$PWD
cd "$(dirname "$0")/.."
repo=$PWD

job=${1:-}
shift || true
requirements=${QD_REQUIREMENTS:-requirements.txt}
if [ ! -f "$requirements" ]; then
    echo "run.sh: no requirements file $requirements" >&2
    exit 2
fi
version=$(sed -n '1s/^# python: *\([0-9]*\.[0-9]*\) *$/\1/p' "$requirements")
if [ -z "$version" ]; then
    echo "run.sh: $requirements does not start with a '# python: X.Y' line" >&2
    exit 2
fi

# Prints the path of a working python$version: the one on PATH (a pyenv shim for another
# version fails to run, and is passed over), else pyenv's newest $version.N.
find_python() {
    if "python$version" -c '' 2>/dev/null; then
        command -v "python$version"
        return
    fi
    command -v pyenv >/dev/null || return 1
    local release
    release=$(pyenv versions --bare --skip-aliases 2>/dev/null \
        | grep -E "^${version//./\\.}\.[0-9]+$" | sort -V | tail -n 1)
    [ -n "$release" ] || return 1
    local python
    python="$(pyenv prefix "$release")/bin/python$version"
    "$python" -c '' 2>/dev/null && echo "$python"
}

name=$(basename "$requirements" .txt)
venv=.venv${name#requirements}
farm=farm-requirements.txt  # not requirements-*.txt: that names a bpy toolchain (QD_REQUIREMENTS)
stamp="$venv/.installed-$(cat "$requirements" "$farm" | sha1sum | cut -c1-12)"

if [ ! -e "$stamp" ]; then
    if ! python=$(find_python); then
        echo "run.sh: $requirements needs Python $version: install python$version (on PATH or through pyenv)" >&2
        exit 2
    fi
    echo "setting up $venv from $requirements with $python (bpy is about 800 MB)..." >&2
    clear=()
    if [ -x "$venv/bin/python" ] && ! "$venv/bin/python" -c "import sys; sys.exit(f'{sys.version_info[0]}.{sys.version_info[1]}' != '$version')"; then
        clear=(--clear)   # made with another Python: start again
    fi
    "$python" -m venv "${clear[@]}" "$venv"
    # The venv's own pip reads every wheel pinned here, compiling nothing (pip compiles one file
    # at a time); compileall then compiles them all in parallel, once. Left to the imports,
    # every test worker and bpy subprocess would compile bpy's scripts again wherever Python
    # keeps no bytecode (PYTHONDONTWRITEBYTECODE): importing bpy took 2.5 s of processor time
    # instead of 1 s. A module that does not compile here fails at its import as before.
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-compile -r "$requirements" -r "$farm"
    packages=$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
    "$venv/bin/python" -m compileall -q -j 0 "$packages" >/dev/null || true
    touch "$stamp"
fi

case "$job" in
    movie) cd "$caller" && exec "$repo/$venv/bin/python" "$repo/scripts/render_movie.py" "$@" ;;
    test) exec "$venv/bin/python" -m pytest -n auto --dist worksteal "$@" ;;  # a worker a core; -n 0 for one process
    build) exec "$venv/bin/python" scripts/build_extension.py "$@" ;;
    lint) "$venv/bin/python" -m ruff check "$@" . && exec "$venv/bin/python" -m ruff format --check "$@" . ;;
    typecheck) exec "$venv/bin/python" -m mypy "$@" ;;
    *) echo "usage: bash scripts/run.sh movie|test|build|lint|typecheck [options]" >&2; exit 2 ;;
esac
