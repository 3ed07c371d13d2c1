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

die() { echo "debian_blender: $*" >&2; exit 2; }

[ "$(id -u)" = 0 ] || die "needs root (debootstrap, chroot and mount)"

host_mirror() {
    # The first Debian archive (a URI ending in /debian) named by an enabled apt source.
    local files=() file
    for file in /etc/apt/sources.list /etc/apt/sources.list.d/*.list /etc/apt/sources.list.d/*.sources; do
        [ -f "$file" ] && files+=("$file")
    done
    [ ${#files[@]} -gt 0 ] || return 0
    awk '/^[ \t]*#/ { next }
         /^URIs:/ { for (i = 2; i <= NF; i++) print $i; next }
         $1 == "deb" { for (i = 2; i <= NF; i++) if ($i !~ /^\[/) { print $i; break } }' "${files[@]}" \
        | sed 's,/*$,,' | grep -m1 -E '^https?://.*/debian$' || true
}

mounted_under() {
    # Mount points at or below $1 (so that nothing is ever deleted through a live mount).
    awk -v dir="$1" '$5 == dir || index($5, dir "/") == 1 { print $5 }' /proc/self/mountinfo
}

in_chroot() {
    # A command in the chroot with a clean environment (none of the host's venv or paths).
    local dir=$1
    shift
    chroot "$dir" /usr/bin/env -i -C "$repo" PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
        HOME=/root LANG=C.UTF-8 DEBIAN_FRONTEND=noninteractive "$@"
}

mount_all() {
    # /proc, /sys, /dev, and the repository and any further folders at their own paths.
    local dir=$1 shared
    shift
    mount -t proc proc "$dir/proc"
    mount --rbind /sys "$dir/sys" && mount --make-rslave "$dir/sys"
    mount --rbind /dev "$dir/dev" && mount --make-rslave "$dir/dev"
    for shared in "$repo" "$@"; do
        mkdir -p "$dir$shared"
        mount --bind "$shared" "$dir$shared"
    done
}

unmount_all() {
    local dir=$1 point
    # Deepest first; a busy mount is detached lazily rather than left behind.
    for point in $(mounted_under "$dir" | sort -r); do
        umount "$point" 2>/dev/null || umount -l "$point" || true
    done
}

bootstrap() {
    # A minimal Debian sid in $root, built aside and renamed when complete.
    local mirror=${QD_DEBIAN_MIRROR:-$(host_mirror)}
    [ -n "$mirror" ] || die "no Debian archive in the host's apt sources; set QD_DEBIAN_MIRROR"
    local partial="$root.partial"
    [ -z "$(mounted_under "$partial")" ] || die "$partial has mounts; unmount them first"
    rm -rf "$partial"   # an interrupted bootstrap starts over
    if ! command -v debootstrap >/dev/null; then
        apt-get update -q
        DEBIAN_FRONTEND=noninteractive apt-get install -y -q debootstrap
    fi
    echo "debian_blender: debootstrap sid from $mirror into $partial" >&2
    mkdir -p "$partial"
    debootstrap --variant=minbase sid "$partial" "$mirror" >&2
    # The archive's Release file can be older than its Valid-Until date says it may be.
    printf '%s\n' 'Acquire::Check-Valid-Until "false";' 'APT::Install-Recommends "false";' \
        > "$partial/etc/apt/apt.conf.d/99qd"
    printf '#!/bin/sh\nexit 101\n' > "$partial/usr/sbin/policy-rc.d"   # start no services
    chmod +x "$partial/usr/sbin/policy-rc.d"
    cp /etc/resolv.conf "$partial/etc/resolv.conf" 2>/dev/null || true
    [ -e "$partial/etc/mtab" ] || ln -s /proc/self/mounts "$partial/etc/mtab"
    mv -T "$partial" "$root"
}

setup() {
    # Idempotent: bootstraps once, installs the packages again only when their list changed
    # (or an install was interrupted); $root/.qd-packages records the list installed.
    mkdir -p "$(dirname "$root")"
    exec 8>"$root.lock"
    flock -w "$lock_seconds" 8 || die "another session of $root holds $root.lock"
    [ -d "$root" ] || bootstrap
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
    [ -z "$(mounted_under "$root")" ] || die "$root is already mounted (a session that did not end?)"
    trap 'unmount_all "$root"' EXIT
    trap "exit 130" INT
    trap "exit 143" TERM
    mount_all "$root" ${work:+"$work"}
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
        session .venv/bin/python -m pytest tests/blender_binary --basetemp="$work/pytest" "$@" ;;
    *) die "usage: bash scripts/debian_blender.sh setup|run CMD [ARGS...]|test [pytest options]" ;;
esac
