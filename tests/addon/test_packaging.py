"""The extension zip: built and validated by Blender's tooling, installed, used and disabled."""

import json
import os
import re
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

from qd_addon.exports import web_twin
from scripts.build_extension import build

REPO = Path(__file__).resolve().parents[2]
MANIFEST = tomllib.loads((REPO / "blender_manifest.toml").read_text())

INSTALL_AND_USE = r"""
import json, os, sys
import bpy
zip_path, report = sys.argv[-2:]
result = {"install": list(bpy.ops.extensions.package_install_files(
    filepath=zip_path, repo="user_default", enable_on_install=True))}
module = next(a.module for a in bpy.context.preferences.addons if a.module.endswith(".quaternion_demonstrator"))
result["module"] = module
result["add"] = list(bpy.ops.qd.add_demonstrator())
result["multiply"] = list(bpy.ops.qd.multiply(axis="j"))
result["q"] = list(bpy.context.active_object.qd.q)
result["disable"] = list(bpy.ops.preferences.addon_disable(module=module))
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


def test_zip_holds_only_the_add_on(tmp_path):
    path = build(tmp_path)
    assert path.name == f"{MANIFEST['id']}-{MANIFEST['version']}.zip"
    names = zipfile.ZipFile(path).namelist()
    assets = {
        "assets/fonts/DejaVuSansMono.woff2",
        "assets/fonts/DejaVuSans.ttf",
        "assets/fonts/DejaVuSans-Bold.ttf",
        "assets/fonts/LICENSE-DejaVu.txt",
    }
    assert {"blender_manifest.toml", "__init__.py", "LICENSE", "qd_addon/core/demonstrator.py"} | assets <= set(names)
    page = {"twin.html", "twin.css", "twin.js", "qd_core.js", "view.js"}  # the web twin's page and its modules
    assert {f"assets/web/{name}" for name in page} <= set(names)
    three = f"assets/web/three-{web_twin.THREE_VERSION}/"
    assert {f"{three}{path}.gz" for path, _ in web_twin.THREE_MODULES.values()} | {f"{three}LICENSE"} <= set(names)
    assert path.stat().st_size < 750_000  # the fonts, three.js gzipped, the code: about 490 KB
    assert all(
        n in ("blender_manifest.toml", "__init__.py", "LICENSE")
        or n.startswith("assets/")
        or (n.startswith("qd_addon/") and n.endswith(".py"))
        for n in names
    ), names
    assert list(tmp_path.iterdir()) == [path]  # nothing half-written left beside it


def test_the_zip_installs_enables_works_and_disables_cleanly(tmp_path):
    path = build(tmp_path / "dist")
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
