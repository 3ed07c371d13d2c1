"""Build the extension zip, dist/<id>-<version>.zip, with Blender's own extension tooling.

Run: bash scripts/run.sh build   (or: .venv/bin/python scripts/build_extension.py [options],
or with a Blender binary: blender -b -P scripts/build_extension.py -- [options])
Blender's builder validates the manifest and packs the repository root, leaving out what
``[build] paths_exclude_pattern`` lists (tests, scripts, benchmarks...). The zip is written
under a temporary name and renamed, so a failed build leaves no partial zip.
"""

import argparse
import os
import sys
import tempfile
import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from qd_addon.pipeline.cli import command_line_arguments  # noqa: E402 - importable once the repository is on sys.path


def build(output_dir):
    """Build the zip into ``output_dir``; returns its path. Raises RuntimeError on failure."""
    import bpy  # noqa: F401  (puts Blender's bundled add-ons, bl_pkg among them, on sys.path)
    from bl_pkg import bl_extension_cli

    manifest = tomllib.loads((REPO / "blender_manifest.toml").read_text())
    output_dir.mkdir(parents=True, exist_ok=True)
    target = output_dir / f"{manifest['id']}-{manifest['version']}.zip"
    handle, partial = tempfile.mkstemp(suffix=".zip", dir=output_dir)
    os.close(handle)
    os.remove(partial)
    status = bl_extension_cli.cli_extension_handler(["build", "--source-dir", str(REPO), "--output-filepath", partial])
    if status or not os.path.exists(partial):
        if os.path.exists(partial):
            os.remove(partial)
        raise RuntimeError(f"Blender's extension build failed (status {status})")
    os.replace(partial, target)
    return target


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output-dir", type=Path, default=REPO / "dist", help="where the zip goes (default dist/)")
    args = parser.parse_args(argv)
    try:
        print(build(args.output_dir))
    except RuntimeError as error:
        print(f"build_extension: {error}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(command_line_arguments()))
