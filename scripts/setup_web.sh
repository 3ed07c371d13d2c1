#!/usr/bin/env bash
# Fetch three.js for the web twins (scripts/render_movie.py --out x.html, the add-on's Export
# Web Twin): `npm pack` of the pinned version from the npm registry, its integrity checked
# against the pin in qd_addon/exports/web_twin.py, unpacked into the cache folder ($QD_WEB_CACHE, else
# ~/.cache/qd/web), outside the repository. Needs node and npm; does nothing when present.
set -euo pipefail
cd "$(dirname "$0")/.."
pin() { sed -n "s/^$1 = (\?\"\([^\"]*\)\".*/\1/p" qd_addon/exports/web_twin.py; }
version=$(pin THREE_VERSION)
integrity=$(python3 -c "import ast,sys; t=ast.parse(open('qd_addon/exports/web_twin.py').read())
print(next(ast.literal_eval(n.value) for n in t.body if isinstance(n, ast.Assign) and n.targets[0].id == 'THREE_INTEGRITY'))")
cache=${QD_WEB_CACHE:-$HOME/.cache/qd/web}
target="$cache/three-$version"
if [ -f "$target/package/build/three.module.min.js" ]; then
    exit 0
fi
command -v npm >/dev/null || { echo "setup_web.sh: npm is needed to fetch three.js $version" >&2; exit 2; }
mkdir -p "$cache"
work=$(mktemp -d "$cache/.partial-XXXXXX")
trap 'rm -rf "$work"' EXIT
(cd "$work" && npm pack "three@$version" --silent >/dev/null)
tarball="$work/three-$version.tgz"
actual="sha512-$(openssl dgst -sha512 -binary "$tarball" | base64 -w0)"
if [ "$actual" != "$integrity" ]; then
    echo "setup_web.sh: three-$version.tgz has integrity $actual, expected $integrity" >&2
    exit 2
fi
mkdir "$work/three-$version"
tar -xzf "$tarball" -C "$work/three-$version"
mv -T "$work/three-$version" "$target"
echo "three.js $version in $target" >&2
