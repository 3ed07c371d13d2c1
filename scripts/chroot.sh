# What the chroot scripts share (debian_blender.sh, windows_wine.sh source it): the host's Debian
# archive, a minimal Debian bootstrapped once, the mounts of a session and a clean environment.
# The sourcing script sets `repo` (the repository's real path) and `root` (its chroot), and
# defines die().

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
    # A command in the chroot $1 with a clean environment (none of the host's venv or paths).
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

begin_session() {
    # Mount $root (and the folders given) for the rest of this script, undone on exit whatever
    # the exit; refused if it is mounted already.
    [ -z "$(mounted_under "$root")" ] || die "$root is already mounted (a session that did not end?)"
    trap 'unmount_all "$root"' EXIT
    trap "exit 130" INT
    trap "exit 143" TERM
    mount_all "$root" "$@"
}

unmount_all() {
    local dir=$1 point
    # Deepest first; a busy mount is detached lazily rather than left behind.
    for point in $(mounted_under "$dir" | sort -r); do
        umount "$point" 2>/dev/null || umount -l "$point" || true
    done
}

bootstrap() {
    # A minimal Debian $1 (a suite: sid, trixie) in $2, built aside and renamed when complete.
    local suite=$1 root=$2
    local mirror=${QD_DEBIAN_MIRROR:-$(host_mirror)}
    [ -n "$mirror" ] || die "no Debian archive in the host's apt sources; set QD_DEBIAN_MIRROR"
    local partial="$root.partial"
    [ -z "$(mounted_under "$partial")" ] || die "$partial has mounts; unmount them first"
    rm -rf "$partial"   # an interrupted bootstrap starts over
    if ! command -v debootstrap >/dev/null; then
        apt-get update -q
        DEBIAN_FRONTEND=noninteractive apt-get install -y -q debootstrap
    fi
    echo "debootstrap $suite from $mirror into $partial" >&2
    mkdir -p "$partial"
    debootstrap --variant=minbase "$suite" "$partial" "$mirror" >&2
    # The archive's Release file can be older than its Valid-Until date says it may be.
    printf '%s\n' 'Acquire::Check-Valid-Until "false";' 'APT::Install-Recommends "false";' \
        > "$partial/etc/apt/apt.conf.d/99qd"
    printf '#!/bin/sh\nexit 101\n' > "$partial/usr/sbin/policy-rc.d"   # start no services
    chmod +x "$partial/usr/sbin/policy-rc.d"
    cp /etc/resolv.conf "$partial/etc/resolv.conf" 2>/dev/null || true
    [ -e "$partial/etc/mtab" ] || ln -s /proc/self/mounts "$partial/etc/mtab"
    mv -T "$partial" "$root"
}
