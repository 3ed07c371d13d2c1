#!/usr/bin/env bash
# What the browser tests (tests/web) need, installed when missing: Debian's Chromium (headless,
# WebGL 2 through SwiftShader; apt-get, as root or through sudo), and node's npm for the test that
# re-creates the vendored three.js from the npm registry (scripts/vendor_three.sh).
# Then: bash scripts/run.sh test tests/web
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v chromium >/dev/null && ! command -v chromium-browser >/dev/null; then
    sudo=()
    [ "$(id -u)" -eq 0 ] || sudo=(sudo)
    "${sudo[@]}" apt-get update -qq
    "${sudo[@]}" apt-get install -y -qq chromium >/dev/null
fi
if ! command -v npm >/dev/null; then
    sudo=()
    [ "$(id -u)" -eq 0 ] || sudo=(sudo)
    "${sudo[@]}" apt-get update -qq
    "${sudo[@]}" apt-get install -y -qq npm >/dev/null
fi
