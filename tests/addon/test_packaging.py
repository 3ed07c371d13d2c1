"""The extension's zips, one a platform: built and validated by Blender's tooling, each with its
platform's ffmpeg wheel (pinned) and qd's wheel of eSpeak NG (made from espeakng-loader's, pinned:
its library and data byte for byte, the GPL's text, no code), their sizes as the docs state them;
this machine's installed, used (the voice spoken by the bundled engine) and disabled."""

import base64
import hashlib
import json
import os
import re
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

from qd_addon.exports import web_twin
from scripts.build_extension import (
    ENGINE_SOURCES,
    UPSTREAM,
    _digest,
    build,
    engine_wheel,
    fetch_wheels,
    pinned_hashes,
)

REPO = Path(__file__).resolve().parents[2]
MANIFEST = tomllib.loads((REPO / "blender_manifest.toml").read_text())

INSTALL_AND_USE = r"""
import importlib, json, os, sys
import bpy
zip_path, report = sys.argv[-2:]
result = {"install": list(bpy.ops.extensions.package_install_files(
    filepath=zip_path, repo="user_default", enable_on_install=True))}
module = next(a.module for a in bpy.context.preferences.addons if a.module.endswith(".quaternion_demonstrator"))
result["module"] = module
result["add"] = list(bpy.ops.qd.add_demonstrator())
result["multiply"] = list(bpy.ops.qd.multiply(axis="j"))
result["q"] = list(bpy.context.active_object.qd.q)
site = os.path.join(bpy.utils.user_resource("EXTENSIONS"), ".local", "lib",
                    "python{}.{}".format(*sys.version_info[:2]), "site-packages", "imageio_ffmpeg")
result["wheel"] = sorted(os.listdir(os.path.join(site, "binaries")))  # where Blender installs wheels
espeak = importlib.import_module(module + ".qd_addon.pipeline.espeak")  # the installed one
result["engine"] = [str(path) for path in espeak.library_paths()[0]]
result["spoken"] = espeak.speak(["one, two, three"])[0]
result["engine_used"] = str(espeak._chosen[0])
result["disable"] = list(bpy.ops.preferences.addon_disable(module=module))
result["wheel_left"] = os.path.exists(site)
result["engine_left"] = os.path.exists(os.path.dirname(result["engine"][0]))
result["left"] = {
    "property": hasattr(bpy.types.Object, "qd"),
    "operators": [name for name in dir(bpy.ops.qd)],
    "handlers": [h.__name__ for hs in (bpy.app.handlers.frame_change_pre, bpy.app.handlers.load_post) for h in hs
                 if "quaternion_demonstrator" in getattr(h, "__module__", "")],
}
with open(report, "w") as out:
    json.dump(result, out)
os._exit(0)  # bpy 4.2 and 4.5 crash or hang at interpreter exit: see qd_addon/pipeline/cli.py
"""


@pytest.fixture(scope="module")
def wheels():
    """The manifest's wheels, fetched and made where missing."""
    return fetch_wheels()


@pytest.fixture(scope="module")
def zips(tmp_path_factory):
    """The platform zips, built once for the module: {Blender's platform name: path}."""
    folder = tmp_path_factory.mktemp("dist")
    built = build(folder)
    assert sorted(os.listdir(folder)) == sorted(path.name for path in built)  # nothing half-written beside them
    prefix = f"{MANIFEST['id']}-{MANIFEST['version']}-"
    return {path.stem.removeprefix(prefix).replace("_", "-"): path for path in built}


def this_platform():
    import bpy  # noqa: F401  (puts Blender's bundled add-ons, bl_pkg among them, on sys.path)
    from bl_pkg.cli import blender_ext

    return blender_ext.platform_from_this_system()


def test_one_zip_a_platform_each_with_its_own_wheels(zips):
    """Which wheels go with which platform, as Blender's own tooling reads a wheel's name: its
    ffmpeg and its engine, no other."""
    import bpy  # noqa: F401
    from bl_pkg.cli import blender_ext

    assert sorted(zips) == sorted(MANIFEST["platforms"]) and this_platform() in zips
    for platform, path in zips.items():
        wheels = sorted(name for name in zipfile.ZipFile(path).namelist() if name.endswith(".whl"))
        assert [Path(wheel).name.split("-")[0] for wheel in wheels] == ["imageio_ffmpeg", "qd_espeak_ng"], wheels
        for wheel in wheels:
            tag = Path(wheel).stem.split("-")[-1]
            assert blender_ext.blender_platforms_from_wheel_platform(tag) == [platform], wheel
            assert f"./{wheel}" in MANIFEST["wheels"]
    assert len(MANIFEST["wheels"]) == 2 * len(MANIFEST["platforms"])


def test_the_wheels_are_the_pinned_releases(wheels):
    """imageio-ffmpeg's wheels as they are, and espeakng-loader's (each engine wheel's source)."""
    pins = (REPO / "extension-wheels.txt").read_text()
    assert re.search(r"^imageio-ffmpeg==0\.8\.2 ", pins, re.M) and re.search(r"^espeakng-loader==0\.2\.4 ", pins, re.M)
    ffmpeg = [REPO / wheel for wheel in MANIFEST["wheels"] if "/imageio_ffmpeg-" in wheel]
    engines = [Path(wheel).stem.split("-")[-1] for wheel in MANIFEST["wheels"] if "/qd_espeak_ng-" in wheel]
    assert sorted(engines) == sorted(ENGINE_SOURCES) and len(ffmpeg) == len(engines)
    sources = [UPSTREAM / ENGINE_SOURCES[tag] for tag in engines]
    assert {_digest(wheel) for wheel in ffmpeg + sources} == pinned_hashes()
    assert "/wheels/" in (REPO / ".gitignore").read_text().splitlines()  # never committed


@pytest.mark.parametrize("tag", sorted(ENGINE_SOURCES))
def test_the_engine_wheel_is_espeakng_loaders_library_and_data_and_the_gpl(tag, tmp_path, wheels):
    """Read against espeakng-loader's wheel itself: its library and every file of espeak-ng-data,
    byte for byte, under qd_espeak_ng/; the GPL's text; a README naming the source and its digest;
    no Python (the loader's __init__.py, which states no licence, left out); each file in the
    RECORD with its digest; the same bytes when made again."""
    (wheel,) = [REPO / name for name in MANIFEST["wheels"] if name.endswith(f"-{tag}.whl") and "qd_espeak_ng" in name]
    source = UPSTREAM / ENGINE_SOURCES[tag]
    upstream = zipfile.ZipFile(source)
    made = zipfile.ZipFile(wheel)
    library = {"win": "espeak-ng.dll", "mac": "libespeak-ng.dylib"}.get(tag[:3], "libespeak-ng.so")
    expected = {f"espeakng_loader/{library}"} | {
        name for name in upstream.namelist() if name.startswith("espeakng_loader/espeak-ng-data/") and name[-1] != "/"
    }
    assert len(expected) > 300
    for name in expected:
        assert made.read(name.replace("espeakng_loader/", "qd_espeak_ng/", 1)) == upstream.read(name), name
    ours = {"qd_espeak_ng/COPYING", "qd_espeak_ng/README.txt"}
    info = {f"qd_espeak_ng-1.52.0.dist-info/{name}" for name in ("METADATA", "WHEEL", "RECORD")}
    assert set(made.namelist()) == {n.replace("espeakng_loader/", "qd_espeak_ng/", 1) for n in expected} | ours | info
    assert not any(name.endswith((".py", ".pyc", ".so.1", ".1.dylib")) for name in made.namelist())
    assert made.read("qd_espeak_ng/COPYING") == (REPO / "LICENSE").read_bytes()
    readme = made.read("qd_espeak_ng/README.txt").decode()
    assert source.name in readme and _digest(source) in readme and "GNU General Public License, version 3" in readme
    assert "https://github.com/espeak-ng/espeak-ng/tree/1.52.0" in readme
    assert f"Tag: py3-none-{tag}" in made.read("qd_espeak_ng-1.52.0.dist-info/WHEEL").decode()
    record = made.read("qd_espeak_ng-1.52.0.dist-info/RECORD").decode().splitlines()
    assert len(record) == len(made.namelist())
    for line in record[:-1]:
        name, digest, size = line.split(",")
        data = made.read(name)
        assert digest == "sha256=" + base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
        assert int(size) == len(data)
    again = tmp_path / wheel.name
    engine_wheel(again)
    assert again.read_bytes() == wheel.read_bytes()


def test_zip_holds_only_the_add_on(zips):
    path = zips[this_platform()]
    archive = zipfile.ZipFile(path)
    names = archive.namelist()
    assets = {
        "assets/fonts/DejaVuSansMono.woff2",
        "assets/fonts/DejaVuSans.ttf",
        "assets/fonts/DejaVuSans-Bold.ttf",
        "assets/fonts/LICENSE-DejaVu.txt",
    }
    assert {"blender_manifest.toml", "__init__.py", "LICENSE", "qd_addon/core/demonstrator.py"} | assets <= set(names)
    assert {"qd_addon/pipeline/render.py", "qd_addon/pipeline/background.py", "qd_addon/ui/render_lesson.py"} <= set(
        names
    )
    page = {
        "twin.html",
        "twin.css",
        "twin.js",
        "qd_core.js",
        "view.js",
        "demonstrator.js",
    }  # the pages and their modules
    assert {f"assets/web/{name}" for name in page} <= set(names)
    three = f"assets/web/three-{web_twin.THREE_VERSION}/"
    assert {f"{three}{path}.gz" for path, _ in web_twin.THREE_MODULES.values()} | {f"{three}LICENSE"} <= set(names)
    wheels = [name for name in names if name.startswith("wheels/")]
    code = path.stat().st_size - sum(archive.getinfo(wheel).compress_size for wheel in wheels)
    assert len(wheels) == 2 and code < 750_000  # the fonts, three.js gzipped, the code: about 630 KB
    assert all(
        n in ("blender_manifest.toml", "__init__.py", "LICENSE", *wheels)
        or n.startswith("assets/")
        or (n.startswith("qd_addon/") and n.endswith(".py"))
        for n in names
    ), names


def stated_sizes():
    """{zip name: megabytes} as docs/installing.md's table states them."""
    table = (REPO / "docs" / "installing.md").read_text(encoding="utf-8")
    return {
        name: float(size) for name, size in re.findall(r"^\| [^|]+ \| `([^`]+\.zip)` \| ([\d.]+) MB \|$", table, re.M)
    }


def test_the_docs_state_each_zips_size(zips):
    """To the 0.1 MB the table gives (and the code's growth of a few KB a change): rebuild and
    update the table when this fails."""
    measured = {path.name: path.stat().st_size / 1e6 for path in zips.values()}
    stated = stated_sizes()
    assert sorted(stated) == sorted(measured)
    assert all(abs(measured[name] - stated[name]) <= 0.1 for name in measured), (measured, stated)


def test_the_zip_installs_enables_works_and_disables_cleanly(tmp_path, zips):
    path = zips[this_platform()]
    report = tmp_path / "report.json"
    environment = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"))
    subprocess.run(
        [sys.executable, "-c", INSTALL_AND_USE, str(path), str(report)],
        env=environment,
        check=True,
        capture_output=True,
        cwd=tmp_path,
    )
    result = json.loads(report.read_text())
    assert result["module"] == "bl_ext.user_default.quaternion_demonstrator"
    assert result["install"] == result["add"] == result["multiply"] == result["disable"] == ["FINISHED"]
    assert abs(result["q"][2] - 1.0) < 1e-6
    assert result["left"] == {"property": False, "operators": [], "handlers": []}
    assert (tmp_path / "user" / "extensions" / "user_default" / "quaternion_demonstrator" / "__init__.py").exists()
    assert any(name.startswith("ffmpeg-") for name in result["wheel"]) and not result["wheel_left"]
    site = tmp_path / "user" / "extensions" / ".local" / "lib" / "python{}.{}".format(*sys.version_info[:2])
    bundled = site / "site-packages" / "qd_espeak_ng"
    library = {"win32": "espeak-ng.dll", "darwin": "libespeak-ng.dylib"}.get(sys.platform, "libespeak-ng.so")
    assert result["engine"] == [str(bundled / library), str(bundled / "espeak-ng-data")]  # before the venv's
    assert result["engine_used"] == result["engine"][0] and result["spoken"] == "eSpeak NG 1.52.0"
    assert not result["engine_left"]


def test_the_manifest_asks_for_the_oldest_blender_tested():
    tested = [
        tuple(int(part) for part in re.search(r"^bpy==(\d+)\.(\d+)\.", path.read_text(), re.MULTILINE).groups())
        for path in REPO.glob("requirements*.txt")
    ]
    assert len(tested) == 5 and MANIFEST["blender_version_min"] == "{}.{}.0".format(*min(tested))


def test_the_python_package_takes_its_version_from_the_manifest():
    """hatchling's regex version source (re.search, MULTILINE) on the file pyproject names."""
    project = tomllib.loads((REPO / "pyproject.toml").read_text())
    assert project["project"]["dynamic"] == ["version"] and "version" not in project["project"]
    source = project["tool"]["hatch"]["version"]
    match = re.search(source["pattern"], (REPO / source["path"]).read_text(), re.MULTILINE)
    assert match["version"] == MANIFEST["version"] and re.fullmatch(r"\d+\.\d+\.\d+", MANIFEST["version"])
