"""The three.js the web twins inline, vendored in the extension: the pinned release, inlined as it
is, and refused with a clear message when damaged."""

import base64
import gzip
import hashlib
import json
import re
import shutil

import bpy
import pytest

from qd_addon.exports import web_twin

MODULE_URL = "data:text/javascript;base64,"


def test_the_vendored_three_js_is_the_pinned_release_beside_its_licence():
    for path, digest in web_twin.THREE_MODULES.values():
        packed = web_twin.THREE_FOLDER / f"{path}.gz"
        assert packed.stat().st_size < 400_000, packed
        assert hashlib.sha256(gzip.decompress(packed.read_bytes())).hexdigest() == digest, path
    licence = (web_twin.THREE_FOLDER / "LICENSE").read_text(encoding="utf-8")
    assert licence.startswith("The MIT License") and "three.js authors" in licence
    assert web_twin.THREE_FOLDER.name == f"three-{web_twin.THREE_VERSION}" and web_twin.THREE_VERSION == "0.160.0"


def _keyed_scene():
    assert bpy.ops.qd.add_demonstrator() == {"FINISHED"}
    assert bpy.ops.qd.run_program(program="i") == {"FINISHED"}
    scene = bpy.context.scene
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(camera)
    camera.location, camera.rotation_euler = (0.0, -4.0, 0.5), (1.5, 0.0, 0.0)
    scene.camera = camera
    return scene


def test_the_page_inlines_the_vendored_modules_as_they_are(tmp_path):
    _keyed_scene()
    out = tmp_path / "twin.html"
    assert bpy.ops.qd.export_web_twin(filepath=str(out)) == {"FINISHED"}
    html = out.read_text(encoding="utf-8")
    importmap = json.loads(re.search(r'<script type="importmap">(.*?)</script>', html, re.S).group(1))["imports"]
    assert sorted(importmap) == sorted([*web_twin.THREE_MODULES, *web_twin.PAGE_MODULES])  # three.js and the page's own
    for name, (path, _) in web_twin.THREE_MODULES.items():
        inlined = base64.b64decode(importmap[name].removeprefix(MODULE_URL))
        release = gzip.decompress((web_twin.THREE_FOLDER / f"{path}.gz").read_bytes())
        if name.endswith("GLTFLoader.js"):  # its one relative import, named for a data: URL
            release = release.replace(
                b"'../utils/BufferGeometryUtils.js'", b"'three/addons/utils/BufferGeometryUtils.js'"
            )
        assert importmap[name].startswith(MODULE_URL) and inlined == release, name


@pytest.mark.parametrize("damage", ["truncated", "corrupted", "edited", "missing"])
def test_a_damaged_three_js_is_named_and_nothing_is_written(tmp_path, monkeypatch, damage):
    folder = tmp_path / "three"
    shutil.copytree(web_twin.THREE_FOLDER, folder)
    target = folder / "examples/jsm/loaders/GLTFLoader.js.gz"
    if damage == "truncated":
        target.write_bytes(target.read_bytes()[:-100])
    elif damage == "corrupted":  # a byte of the deflate stream flipped
        data = bytearray(target.read_bytes())
        data[len(data) // 2] ^= 0xFF
        target.write_bytes(bytes(data))
    elif damage == "edited":
        target.write_bytes(gzip.compress(gzip.decompress(target.read_bytes()) + b"\n", mtime=0))
    else:
        target.unlink()
    monkeypatch.setattr(web_twin, "THREE_FOLDER", folder)
    _keyed_scene()
    out = tmp_path / "out" / "twin.html"
    state = "not the pinned release" if damage == "edited" else "missing or unreadable"
    with pytest.raises(RuntimeError, match=f"GLTFLoader.js.gz is {state}; reinstall the extension"):
        bpy.ops.qd.export_web_twin(filepath=str(out))
    assert not out.parent.exists()
