"""The extension through Blender's own command line: validated, built, installed from the zip
into a fresh user folder, and enabled in a new session with its operators and assets; a web twin
exported there with nothing of the repository at hand."""

import base64
import gzip
import hashlib
import json
import re
import tomllib
import zipfile
from html.parser import HTMLParser

from qd_addon.exports import web_twin
from tests.blender_binary.conftest import REPO, result_of

MANIFEST = tomllib.loads((REPO / "blender_manifest.toml").read_text())
ZIP_NAME = f"{MANIFEST['id']}-{MANIFEST['version']}.zip"

# Run in a new Blender session after the install: what the enabled extension offers.
USE_INSTALLED = r"""
import json, sys
import bpy
module = "bl_ext.user_default.quaternion_demonstrator"
result = {"enabled": module in bpy.context.preferences.addons,
          "assets": sys.modules[module + ".qd_addon.blender.assets"].path("fonts/DejaVuSansMono.woff2"),
          "add": list(bpy.ops.qd.add_demonstrator()),
          "multiply": list(bpy.ops.qd.multiply(axis="j"))}
result["q"] = list(bpy.context.active_object.qd.q)
print("RESULT " + json.dumps(result))
"""


def test_validate_build_install_and_use(chroot, tmp_path):
    validated = chroot.blender("--command", "extension", "validate", REPO)
    assert "Success" in validated.stdout, validated.stdout
    (tmp_path / "dist").mkdir()
    chroot.blender("--command", "extension", "build", "--source-dir", REPO, "--output-dir", tmp_path / "dist")
    (zip_path,) = (tmp_path / "dist").iterdir()
    assert zip_path.name == ZIP_NAME
    assert "assets/fonts/DejaVuSansMono.woff2" in zipfile.ZipFile(zip_path).namelist()

    user = tmp_path / "user"
    installed = chroot.blender(
        "--command", "extension", "install-file", "-r", "user_default", "-e", zip_path, user=user
    )
    assert 'Installed "quaternion_demonstrator"' in installed.stdout, installed.stdout
    package = user / "extensions" / "user_default" / "quaternion_demonstrator"
    assert (package / "blender_manifest.toml").is_file()

    session = chroot.blender("-b", "--python-expr", USE_INSTALLED, user=user)
    result = result_of(session.stdout)
    assert result["enabled"]
    assert result["assets"] == str(package / "assets" / "fonts" / "DejaVuSansMono.woff2")
    assert result["add"] == result["multiply"] == ["FINISHED"]
    assert [round(c, 6) for c in result["q"]] == [0, 0, 1, 0]  # 1 j = j
    assert "Traceback" not in session.stdout, session.stdout


def test_build_extension_script_takes_its_arguments_after_the_double_dash(chroot, tmp_path):
    built = chroot.blender("-b", "-P", "scripts/build_extension.py", "--", "--output-dir", tmp_path)
    assert [p.name for p in tmp_path.iterdir()] == [ZIP_NAME], built.stdout


# Run from a folder outside the repository, after the install: a short program keyed and
# exported through the installed extension's own operator.
EXPORT_INSTALLED = r"""
import json, os, sys
import bpy
repo, out = sys.argv[sys.argv.index("--") + 1 :]
module = "bl_ext.user_default.quaternion_demonstrator"
result = {"cwd": os.getcwd(),
          "repo_on_path": [p for p in sys.path if os.path.realpath(p or os.getcwd()) == repo],
          "add": list(bpy.ops.qd.add_demonstrator()),
          "program": list(bpy.ops.qd.run_program(program="i j"))}
scene = bpy.context.scene
camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
scene.collection.objects.link(camera)
camera.location, camera.rotation_euler = (0.0, -4.0, 0.5), (1.5, 0.0, 0.0)
scene.camera = camera
result["frames"] = scene.frame_end - scene.frame_start + 1
result["export"] = list(bpy.ops.qd.export_web_twin(filepath=out))
result["exporter"] = sys.modules[module + ".qd_addon.exports.web_twin"].__file__
result["loaded"] = sorted({m.__file__ for m in list(sys.modules.values())
                           if (getattr(m, "__file__", None) or "").startswith(repo + os.sep)})
print("RESULT " + json.dumps(result))
"""


class Elements(HTMLParser):
    """The start tags of a page and the text of each <script> by its type."""

    def __init__(self):
        super().__init__()
        self.tags, self.scripts, self._script = [], {}, None

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        self._script = dict(attrs).get("type") if tag == "script" else None

    def handle_data(self, data):
        if self._script is not None:
            self.scripts[self._script] = self.scripts.get(self._script, "") + data


def test_the_installed_zip_exports_a_web_twin_on_its_own(chroot, tmp_path):
    chroot.blender("--command", "extension", "build", "--source-dir", REPO, "--output-dir", tmp_path)
    user, elsewhere = tmp_path / "user", tmp_path / "elsewhere"
    elsewhere.mkdir()
    chroot.blender("--command", "extension", "install-file", "-r", "user_default", "-e", tmp_path / ZIP_NAME, user=user)
    out = elsewhere / "twin.html"
    session = chroot.blender(
        "-b",
        "--python-expr",
        EXPORT_INSTALLED,
        "--",
        REPO,
        out,
        user=user,
        cwd=elsewhere,
        env={"HOME": str(tmp_path / "home")},
    )
    result = result_of(session.stdout)
    package = user / "extensions" / "user_default" / "quaternion_demonstrator"
    assert result["cwd"] == str(elsewhere) and result["repo_on_path"] == [] and result["loaded"] == []
    assert result["exporter"] == str(package / "qd_addon" / "exports" / "web_twin.py")
    assert result["add"] == result["program"] == result["export"] == ["FINISHED"]
    assert sorted(p.name for p in elsewhere.iterdir()) == ["twin.html", "twin.vtt"]

    html = out.read_text(encoding="utf-8")
    page = Elements()
    page.feed(html)
    page.close()
    assert html.startswith("<!DOCTYPE html>") and {"html", "head", "body", "script", "canvas"} <= set(page.tags)
    three = json.loads(page.scripts["importmap"])["imports"]["three"]
    module = base64.b64decode(three.removeprefix("data:text/javascript;base64,"))
    assert hashlib.sha256(module).hexdigest() == web_twin.THREE_MODULES["three"][1]  # the pinned release
    glb = gzip.decompress(base64.b64decode(re.search(r'id="qd-glb">(.*?)</script>', html, re.S).group(1)))
    assert glb[:4] == b"glTF" and int.from_bytes(glb[8:12], "little") == len(glb)
    document = json.loads(glb[20 : 20 + int.from_bytes(glb[12:16], "little")])
    assert document["asset"]["version"] == "2.0" and document["meshes"] and document["animations"]
    state = json.loads(page.scripts["application/json"])
    assert state["frame_end"] - state["frame_start"] + 1 == result["frames"] > 1
