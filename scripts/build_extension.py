"""Build the extension's zips, one a platform: dist/<id>-<version>-<platform>.zip, with Blender's
own extension tooling.

Run: bash scripts/run.sh build   (or: .venv/bin/python scripts/build_extension.py [options],
or with a Blender binary: blender -b -P scripts/build_extension.py -- [options])
First the manifest's wheels (imageio-ffmpeg's, one a platform) are fetched into wheels/ where
missing, with pip (``pip download --only-binary :all: --platform TAG``, checked against the
hashes in extension-wheels.txt); a wheel already there is checked against them too. Then
Blender's builder (``extension build --split-platforms``) validates the manifest and packs, for
each platform, the repository root and that platform's wheel, leaving out what ``[build]
paths_exclude_pattern`` lists (tests, scripts, benchmarks...). The zips are built in a temporary
folder beside their final place and moved there only once all are built: a failed build leaves
no partial zip.
"""

import argparse
import hashlib
import os
import re
import shutil
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from qd_addon.pipeline.cli import command_line_arguments  # noqa: E402 - importable once the repository is on sys.path

PINNED = REPO / "extension-wheels.txt"


def manifest():
    return tomllib.loads((REPO / "blender_manifest.toml").read_text())


def pinned_hashes():
    """The sha256 digests extension-wheels.txt allows."""
    return set(re.findall(r"--hash=sha256:([0-9a-f]{64})", PINNED.read_text()))


def _digest(path):
    sha = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            sha.update(block)
    return sha.hexdigest()


def fetch_wheels():
    """The manifest's wheels, each fetched with pip where missing and checked against the pinned
    hashes; their paths. RuntimeError naming what failed."""
    allowed = pinned_hashes()
    wheels = [(REPO / relative).resolve() for relative in manifest().get("wheels", [])]
    for wheel in wheels:
        if not wheel.is_file():
            _download(wheel)
        if _digest(wheel) not in allowed:
            raise RuntimeError(f"{wheel.relative_to(REPO)} is not a wheel extension-wheels.txt pins: remove it")
    return wheels


def _download(wheel):
    """Fetch ``wheel`` (a path whose name is the wheel's file name) with pip, into a temporary
    folder beside it, then move it into place."""
    tag = wheel.name.removesuffix(".whl").split("-")[-1]  # the platform tag: manylinux_2_28_x86_64
    wheel.parent.mkdir(exist_ok=True)
    with tempfile.TemporaryDirectory(dir=wheel.parent) as folder:
        command = [sys.executable, "-m", "pip", "download", "--no-deps", "--only-binary", ":all:", "--platform", tag]
        command += ["--require-hashes", "-r", str(PINNED), "-d", folder, "--quiet"]
        result = subprocess.run(command, capture_output=True, text=True)
        fetched = Path(folder) / wheel.name
        if result.returncode or not fetched.is_file():
            said = " ".join((result.stderr or result.stdout).split())[-300:]
            raise RuntimeError(
                f"cannot fetch {wheel.name} with {Path(sys.executable).name} -m pip ({said or 'it wrote another file'}); "
                "run `bash scripts/run.sh build`, whose Python has pip"
            )
        os.replace(fetched, wheel)


def build(output_dir):
    """Build one zip a platform into ``output_dir``; their paths. Raises RuntimeError on failure."""
    import bpy  # noqa: F401  (puts Blender's bundled add-ons, bl_pkg among them, on sys.path)
    from bl_pkg import bl_extension_cli

    fetch_wheels()
    output_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=output_dir, prefix=".build-") as partial:
        arguments = ["build", "--split-platforms", "--source-dir", str(REPO), "--output-dir", partial]
        status = bl_extension_cli.cli_extension_handler(arguments)
        built = sorted(Path(partial).glob("*.zip"))
        if status or len(built) != len(manifest()["platforms"]):
            raise RuntimeError(f"Blender's extension build failed (status {status}, {len(built)} zips)")
        targets = [output_dir / zip_path.name for zip_path in built]
        for zip_path, target in zip(built, targets):
            shutil.move(zip_path, target)
    return targets


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output-dir", type=Path, default=REPO / "dist", help="where the zips go (default dist/)")
    args = parser.parse_args(argv)
    try:
        for path in build(args.output_dir):
            print(path)
    except RuntimeError as error:
        print(f"build_extension: {error}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(command_line_arguments()))
