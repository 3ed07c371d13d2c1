#!/usr/bin/env bash
# Debian's own Blender (the `blender` package of Debian unstable), in a chroot, for testing qd
# with a real Blender binary rather than the bpy module. Needs root.
#   bash scripts/debian_blender.sh setup               create the chroot once (reused after)
#   bash scripts/debian_blender.sh run CMD [ARGS...]   run CMD in it, e.g. `run blender --version`
#   bash scripts/debian_blender.sh test [PYTEST ARGS]  the real-binary tests, tests/blender_binary/
# QD_DEBIAN_ROOT: where the chroot lives (default /var/cache/qd-debian; about 2 GB).
# QD_DEBIAN_MIRROR: the Debian archive (default: the one the host's apt sources use).
# QD_DEBIAN_SHARE: a host folder that `run` also mounts in the chroot, at its own path.
# During `run` and `test` /proc, /sys and /dev and the repository (at its own path) are
# mounted in the chroot; the mounts are undone on exit, whatever the exit.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd -P)
root=${QD_DEBIAN_ROOT:-/var/cache/qd-debian}
root=${root%/}
work=${QD_DEBIAN_SHARE:-}
# Blender, bl_pkg's needs (cattrs, requests), Mesa's EGL and GL for EEVEE and Workbench,
# an X server and the GUI test's tools, ffmpeg to decode what is rendered.
packages=(blender python3-numpy python3-cattr python3-requests libegl1 libegl-mesa0 libgl1-mesa-dri
          libglx-mesa0 xvfb xauth xdotool imagemagick ffmpeg)
lock_seconds=3600   # one session at a time: a second waits for the first, at most this long
# shellcheck source=scripts/chroot.sh
source scripts/chroot.sh

die() { echo "debian_blender: $*" >&2; exit 2; }

[ "$(id -u)" = 0 ] || die "needs root (debootstrap, chroot and mount)"

setup() {
    # Idempotent: bootstraps once, installs the packages again only when their list changed
    # (or an install was interrupted); $root/.qd-packages records the list installed.
    mkdir -p "$(dirname "$root")"
    exec 8>"$root.lock"
    flock -w "$lock_seconds" 8 || die "another session of $root holds $root.lock"
    [ -d "$root" ] || bootstrap sid "$root"
    [ "$(cat "$root/.qd-packages" 2>/dev/null)" = "${packages[*]}" ] && return 0
    [ -z "$(mounted_under "$root")" ] || die "$root is already mounted (a session that did not end?)"
    trap 'unmount_all "$root"' EXIT
    mount_all "$root"
    in_chroot "$root" apt-get update -q >&2
    in_chroot "$root" apt-get install -y -q --no-install-recommends "${packages[@]}" >&2
    in_chroot "$root" apt-get clean
    unmount_all "$root"
    trap - EXIT
    echo "${packages[*]}" > "$root/.qd-packages"
    echo "debian_blender: ready: $(in_chroot "$root" blender --version 2>/dev/null | head -n1)" >&2
}

session() {
    # Mount (with the folder $work shared too, if set), run "$@" on the host, unmount. The host
    # side reaches the chroot through QD_DEBIAN_ROOT (tests/blender_binary/conftest.py).
    setup
    begin_session ${work:+"$work"}
    QD_DEBIAN_ROOT=$root "$@"
}

job=${1:-}
shift || true
case "$job" in
    setup) setup ;;
    run)
        [ $# -gt 0 ] || die "usage: bash scripts/debian_blender.sh run CMD [ARGS...]"
        session in_chroot "$root" "$@" ;;
    test)
        # pytest's temporary folders live in $work, which the chroot shares at the same path;
        # the GUI's screenshots are kept in QD_ARTIFACTS (default $work/artifacts).
        bash scripts/run.sh test --version >/dev/null   # sets up .venv (with openjd), or finds it done
        work=$(mktemp -d "${TMPDIR:-/tmp}/qd-blender-binary.XXXXXX")
        export QD_ARTIFACTS=${QD_ARTIFACTS:-$work/artifacts}
        echo "debian_blender: working in $work; screenshots in $QD_ARTIFACTS" >&2
        # The zips, the installed user folders and the movies take gigabytes: only the screenshots stay.
        status=0
        session .venv/bin/python -m pytest tests/blender_binary --basetemp="$work/pytest" "$@" || status=$?
        rm -rf "$work/pytest"
        exit $status ;;
    *) die "usage: bash scripts/debian_blender.sh setup|run CMD [ARGS...]|test [pytest options]" ;;
esac
