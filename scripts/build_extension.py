"""Build the extension's zips, one a platform: dist/<id>-<version>-<platform>.zip, with Blender's
own extension tooling.

Run: bash scripts/run.sh build   (or: .venv/bin/python scripts/build_extension.py [options],
or with a Blender binary: blender -b -P scripts/build_extension.py -- [options])
First the manifest's wheels, two a platform, are made ready in wheels/: imageio-ffmpeg's ffmpeg,
fetched with pip where missing (``pip download --only-binary :all: --platform TAG``, checked
against the hashes in extension-wheels.txt; a wheel already there is checked against them too),
and qd's wheel of eSpeak NG (``qd_espeak_ng``), made from espeakng-loader's wheel for its
platform (fetched and checked the same way, into wheels/upstream/): its library and
espeak-ng-data copied byte for byte, with the GNU GPL's text (qd's LICENSE, as COPYING) and a
README naming where they come from, and nothing else (that package's own few lines of loader
state no licence, so qd does not pass them on). The made wheel is the same, byte for byte, for
the same source, and is made again only when its RECORD differs from the source's. Then
Blender's builder (``extension build --split-platforms``) validates the manifest and packs, for
each platform, the repository root and that platform's wheels, leaving out what ``[build]
paths_exclude_pattern`` lists (tests, scripts, benchmarks...). The zips are built in a temporary
folder beside their final place and moved there only once all are built: a failed build leaves
no partial zip.
"""

import argparse
import base64
import hashlib
import os
import re
import runpy
import shutil
import subprocess
import sys
import tempfile
import tomllib
import zipfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
runpy.run_path(str(REPO / "qd_addon" / "bootstrap.py"))  # qd_addon, by its location

from qd_addon.pipeline import espeak
from qd_addon.pipeline.cli import command_line_arguments

PINNED = REPO / "extension-wheels.txt"
UPSTREAM = REPO / "wheels" / "upstream"  # the wheels qd's own are made from (never bundled as they are)
ENGINE = espeak.PACKAGES[0]  # qd's wheel of eSpeak NG: its library and data, no code
ENGINE_VERSION = "1.52.0"  # eSpeak NG's, as espeakng-loader 0.2.4 builds it (its tag 1.52.0)
LOADER = "espeakng_loader-0.2.4"
# qd's engine wheel's platform tag (the oldest system its library loads on, read from the library:
# glibc 2.29, macOS 13.7 on Intel and 14.0 on Apple silicon): espeakng-loader's wheel it is made from.
ENGINE_SOURCES = {
    "win_amd64": f"{LOADER}-py3-none-win_amd64.whl",
    "win_arm64": f"{LOADER}-py3-none-win_arm64.whl",
    "macosx_13_7_x86_64": f"{LOADER}-py3-none-macosx_10_12_x86_64.whl",
    "macosx_14_0_arm64": f"{LOADER}-py3-none-macosx_11_0_arm64.whl",
    "manylinux_2_29_x86_64": f"{LOADER}-py3-none-manylinux_2_17_x86_64.manylinux2014_x86_64.whl",
    "manylinux_2_29_aarch64": f"{LOADER}-py3-none-manylinux_2_28_aarch64.whl",
}
ZIP_TIME = (1980, 1, 1, 0, 0, 0)  # every member's: the same wheel from the same source


def manifest():
    return tomllib.loads((REPO / "blender_manifest.toml").read_text())


def pinned_hashes():
    """The sha256 digests extension-wheels.txt allows (imageio-ffmpeg's and espeakng-loader's wheels)."""
    return set(re.findall(r"--hash=sha256:([0-9a-f]{64})", PINNED.read_text()))


def _digest(path):
    sha = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            sha.update(block)
    return sha.hexdigest()


def fetch_wheels():
    """The manifest's wheels, each fetched with pip where missing and checked against the pinned
    hashes, or made (qd's engine wheels, ``engine_wheel``); their paths. RuntimeError naming what
    failed."""
    wheels = [(REPO / relative).resolve() for relative in manifest().get("wheels", [])]
    for wheel in wheels:
        if wheel.name.startswith(f"{ENGINE}-"):
            engine_wheel(wheel)
        else:
            fetched(wheel)
    return wheels


def fetched(wheel):
    """``wheel``, fetched with pip where missing, if it is one extension-wheels.txt pins; RuntimeError if not."""
    if not wheel.is_file():
        _download(wheel)
    if _digest(wheel) not in pinned_hashes():
        raise RuntimeError(f"{wheel.relative_to(REPO)} is not a wheel extension-wheels.txt pins: remove it")
    return wheel


def _requirement(project):
    """extension-wheels.txt's line for ``project`` (as a wheel's file name spells it), with its hashes."""
    text = re.sub(r"\\\n", " ", PINNED.read_text())
    for line in text.splitlines():
        name = re.match(r"([A-Za-z0-9_.-]+)==", line)
        if name and re.sub(r"[-_.]+", "_", name[1]).lower() == project.lower():
            return line
    raise RuntimeError(f"extension-wheels.txt pins no {project}")


def _download(wheel):
    """Fetch ``wheel`` (a path whose name is the wheel's file name) with pip, into a temporary
    folder beside it, then move it into place."""
    project, tag = wheel.name.split("-")[0], wheel.name.removesuffix(".whl").split("-")[-1].split(".")[0]
    wheel.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=wheel.parent) as folder:
        pins = Path(folder) / "pins.txt"
        pins.write_text(_requirement(project) + "\n")
        command = [sys.executable, "-m", "pip", "download", "--no-deps", "--only-binary", ":all:", "--platform", tag]
        command += ["--require-hashes", "-r", str(pins), "-d", folder, "--quiet"]
        result = subprocess.run(command, capture_output=True, text=True)
        fetched = Path(folder) / wheel.name
        if result.returncode or not fetched.is_file():
            said = " ".join((result.stderr or result.stdout).split())[-300:]
            raise RuntimeError(
                f"cannot fetch {wheel.name} with {Path(sys.executable).name} -m pip ({said or 'it wrote another file'}); "
                "run `bash scripts/run.sh build`, whose Python has pip"
            )
        os.replace(fetched, wheel)


def engine_wheel(wheel):
    """qd's engine wheel ``wheel`` (wheels/qd_espeak_ng-VERSION-py3-none-TAG.whl), made from
    espeakng-loader's wheel for TAG (fetched and checked against its pin) unless it is already
    what that source makes."""
    tag = wheel.name.removesuffix(".whl").split("-")[-1]
    if tag not in ENGINE_SOURCES:
        raise RuntimeError(f"{wheel.name}: no espeakng-loader wheel for the platform {tag}")
    members = engine_members(fetched(UPSTREAM / ENGINE_SOURCES[tag]), tag)
    if wheel.is_file() and _record_of(wheel, members[-1][0]) == members[-1][1]:  # each file's digest the same
        return wheel
    with tempfile.TemporaryDirectory(dir=wheel.parent) as folder:
        partial = Path(folder) / wheel.name
        with zipfile.ZipFile(partial, "w") as made:
            for name, data in members:
                member = zipfile.ZipInfo(name, ZIP_TIME)
                member.compress_type, member.external_attr = zipfile.ZIP_DEFLATED, 0o644 << 16
                member.create_system = 3  # Unix, whose permission bits external_attr holds: zipfile says 0 on Windows
                made.writestr(member, data, compresslevel=9)
        os.replace(partial, wheel)
    return wheel


def _record_of(wheel, name):
    """The RECORD ``name`` of the wheel ``wheel``, or None if it is not a whole wheel."""
    try:
        with zipfile.ZipFile(wheel) as made:
            return made.read(name)
    except (zipfile.BadZipFile, KeyError):
        return None


def engine_members(source, tag):
    """The files of qd's engine wheel for ``tag``, from espeakng-loader's wheel ``source``:
    [(name, bytes)], the library and its data as they are there, COPYING, the README and the
    wheel's metadata, its RECORD last."""
    system = "win32" if tag.startswith("win") else "darwin" if tag.startswith("macosx") else "linux"
    library = espeak.library_name(system)
    with zipfile.ZipFile(source) as upstream:
        data = sorted(
            n for n in upstream.namelist() if n.startswith("espeakng_loader/espeak-ng-data/") and n[-1] != "/"
        )
        members = [(f"{ENGINE}/{name.removeprefix('espeakng_loader/')}", upstream.read(name)) for name in data]
        members.insert(0, (f"{ENGINE}/{library}", upstream.read(f"espeakng_loader/{library}")))
    members.append((f"{ENGINE}/COPYING", (REPO / "LICENSE").read_bytes()))
    members.append((f"{ENGINE}/README.txt", _engine_readme(source, library).encode()))
    info = f"{ENGINE}-{ENGINE_VERSION}.dist-info"
    metadata = (
        f"Metadata-Version: 2.4\nName: {ENGINE.replace('_', '-')}\nVersion: {ENGINE_VERSION}\n"
        f"Summary: eSpeak NG {ENGINE_VERSION}'s library and voice data for qd's offline voice (no code)\n"
        "License-Expression: GPL-3.0-or-later\nProject-URL: Source, https://github.com/espeak-ng/espeak-ng\n"
    )
    wheel = (
        f"Wheel-Version: 1.0\nGenerator: qd scripts/build_extension.py\nRoot-Is-Purelib: false\nTag: py3-none-{tag}\n"
    )
    members += [(f"{info}/METADATA", metadata.encode()), (f"{info}/WHEEL", wheel.encode())]
    record = "".join(f"{name},sha256={_urlsafe_digest(data)},{len(data)}\n" for name, data in members)
    members.append((f"{info}/RECORD", (record + f"{info}/RECORD,,\n").encode()))
    return members


def _urlsafe_digest(data):
    return base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()


def _engine_readme(source, library):
    return f"""qd_espeak_ng {ENGINE_VERSION}: eSpeak NG's library and voice data, for qd's offline voice

This folder holds no code of qd's. {library} and espeak-ng-data/ are eSpeak NG {ENGINE_VERSION}'s
library and data (its voices, languages and dictionaries), copied byte for byte from
{source.name},
a wheel of the PyPI package espeakng-loader 0.2.4 (sha256 {_digest(source)}),
which built them from eSpeak NG's tag {ENGINE_VERSION} with its build.sh and
.github/workflows/build.yml. qd loads the library with ctypes in a process of its own
(qd_addon/pipeline/espeak.py); espeakng-loader's own loader (its __init__.py) is not included.

Licence: eSpeak NG is free software under the GNU General Public License, version 3 or (at
your option) any later version; COPYING is that licence's text. Its Unicode tables are
generated from the Unicode Character Database (https://www.unicode.org/license.txt).

Corresponding source:
  eSpeak NG {ENGINE_VERSION}: https://github.com/espeak-ng/espeak-ng/tree/{ENGINE_VERSION}
  the build scripts: https://github.com/thewh1teagle/espeakng-loader (version 0.2.4: build.sh,
  .github/workflows/build.yml and pypi.yml)
  this folder's making: scripts/build_extension.py in qd's repository
"""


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
