"""The extension through Blender's own command line: validated, built, installed from the zip
into a fresh user folder, and enabled in a new session with its operators and assets."""

import tomllib
import zipfile

from tests.blender_binary.conftest import REPO, result_of

MANIFEST = tomllib.loads((REPO / "blender_manifest.toml").read_text())
ZIP_NAME = f"{MANIFEST['id']}-{MANIFEST['version']}.zip"

# Run in a new Blender session after the install: what the enabled extension offers.
USE_INSTALLED = r"""
import json, sys
import bpy
module = "bl_ext.user_default.quaternion_demonstrator"
result = {"enabled": module in bpy.context.preferences.addons,
          "assets": sys.modules[module + ".qd_addon.assets"].path("fonts/DejaVuSansMono.woff2"),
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
