#!/usr/bin/env bash
# Re-create the vendored three.js of the web twins (assets/web/three-<version>/, or the folder
# given as $1) from the npm registry: `npm pack` of the version pinned in
# qd_addon/exports/web_twin.py, the tarball's sha512 checked against the pin (npm's
# dist.integrity), then the modules the page imports (THREE_MODULES) gzipped beside the package's
# MIT licence. web_twin checks each module's sha256 against its pin at every export; a test
# re-runs this script and compares. Needs node and npm.
set -euo pipefail
cd "$(dirname "$0")/.."
pins=$(python3 - <<'PY'
import ast
tree = ast.parse(open("qd_addon/exports/web_twin.py").read())
values = {n.targets[0].id: ast.literal_eval(n.value) for n in tree.body
          if isinstance(n, ast.Assign) and getattr(n.targets[0], "id", "").startswith("THREE_")
          and not isinstance(n.value, ast.BinOp)}
print(values["THREE_VERSION"], values["THREE_INTEGRITY"], *(path for path, _ in values["THREE_MODULES"].values()))
PY
)
read -r version integrity modules <<<"$pins"
target=${1:-assets/web/three-$version}
if [ -n "${1:-}" ] && [ -e "$target" ]; then
    echo "vendor_three.sh: $target is in the way (give a folder that does not exist yet)" >&2
    exit 2
fi
command -v npm >/dev/null || { echo "vendor_three.sh: npm is needed to fetch three.js $version" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
(cd "$work" && npm pack "three@$version" --silent >/dev/null)
tarball="$work/three-$version.tgz"
actual="sha512-$(openssl dgst -sha512 -binary "$tarball" | base64 -w0)"
if [ "$actual" != "$integrity" ]; then
    echo "vendor_three.sh: three-$version.tgz has integrity $actual, expected $integrity" >&2
    exit 2
fi
tar -xzf "$tarball" -C "$work"
staged="$work/vendored"
for module in $modules; do
    mkdir -p "$staged/$(dirname "$module")"
    gzip -9 -n -c "$work/package/$module" >"$staged/$module.gz"
done
cp "$work/package/LICENSE" "$staged/LICENSE"
mkdir -p "$(dirname "$target")"
rm -rf "$target"
mv -T "$staged" "$target"
echo "three.js $version in $target" >&2
