"""File > Export > Web Twin checks the twin's bounds before any work: a twin too long (frames),
with too many morph targets or too large is reported, cancelled, no frame set and nothing
written; the scene is left as it was."""

import re

import bpy
import pytest

from qd_addon.exports import web_twin

PROGRAM = "i j k"


@pytest.fixture
def keyed_scene(empty_scene):
    assert bpy.ops.qd.add_demonstrator() == {"FINISHED"}
    assert bpy.ops.qd.run_program(program=PROGRAM) == {"FINISHED"}
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    empty_scene.collection.objects.link(camera)
    camera.location, camera.rotation_euler = (0.0, -4.0, 0.5), (1.5, 0.0, 0.0)
    empty_scene.camera = camera
    return empty_scene


@pytest.fixture
def frames_set():
    """The frames set while the test runs (a frame-change handler of the test's own)."""
    found = []

    def seen(scene, depsgraph=None):
        found.append(scene.frame_current)

    bpy.app.handlers.frame_change_pre.append(seen)
    yield found
    bpy.app.handlers.frame_change_pre.remove(seen)


def _contents():
    return {
        kind: sorted(item.name for item in getattr(bpy.data, kind))
        for kind in ("objects", "meshes", "actions", "collections", "scenes", "shape_keys")
    }


def _kept_frames(path, name="QD Belt"):
    state = web_twin.read_page(path.read_text(encoding="utf-8"))[2]
    return {frame for copy, frames in state["keyframes"].items() if state["nodes"][copy] == name for frame in frames}


def test_each_bound_is_reported_before_any_frame_is_set_and_nothing_is_written(
    keyed_scene, frames_set, tmp_path, monkeypatch
):
    written = tmp_path / "written.html"
    assert bpy.ops.qd.export_web_twin(filepath=str(written)) == {"FINISHED"}
    kept = sorted(_kept_frames(written))  # the belt's morph targets, within the real bounds
    keyed_scene.frame_set(7)
    before, frames_set[:] = _contents(), []
    out = tmp_path / "twin.html"
    out.write_text("the previous twin")
    half = len(kept) // 2
    monkeypatch.setattr(web_twin, "MAX_TARGETS", half)
    monkeypatch.setattr(web_twin, "MAX_CHUNKS", 1)
    with pytest.raises(RuntimeError, match=f"QD Belt needs more than {half} morph targets .* by frame {kept[half]} of"):
        bpy.ops.qd.export_web_twin(filepath=str(out))
    monkeypatch.undo()
    monkeypatch.setattr(web_twin, "MAX_GLB_BYTES", 2**16)
    with pytest.raises(RuntimeError, match=r"glTF would hold at least [\d.,]+ MB, more than the 0.1 MB"):
        bpy.ops.qd.export_web_twin(filepath=str(out))
    keyed_scene.frame_end = web_twin.MAX_FRAMES + 1
    with pytest.raises(
        RuntimeError, match=f"{web_twin.MAX_FRAMES + 1} frames: a web twin has at most {web_twin.MAX_FRAMES}"
    ):
        bpy.ops.qd.export_web_twin(filepath=str(out))
    assert frames_set == [] and keyed_scene.frame_current == 7 and _contents() == before
    assert out.read_text() == "the previous twin"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["captions", "twin.html", "written.html"]
    assert [p.name for p in (tmp_path / "captions").iterdir()] == ["written.vtt"]


@pytest.mark.parametrize(
    "name, problem",
    [
        ("CON.html", "'CON.html' is CON, a device on Windows"),
        ("what?/twin.html", "the name 'what?' holds '?'"),
        ("twin .html", None),  # a space inside a name is fine; its .vtt too
    ],
)
def test_a_name_windows_cannot_hold_is_reported_before_any_frame_is_set(
    keyed_scene, frames_set, tmp_path, name, problem
):
    out = tmp_path / name
    if problem is None:
        assert bpy.ops.qd.export_web_twin(filepath=str(out)) == {"FINISHED"}
        assert sorted(p.name for p in tmp_path.iterdir()) == ["captions", "twin .html"]
        assert [p.name for p in (tmp_path / "captions").iterdir()] == ["twin .vtt"]
        return
    with pytest.raises(RuntimeError, match=re.escape(problem)):
        bpy.ops.qd.export_web_twin(filepath=str(out))
    assert frames_set == [] and list(tmp_path.iterdir()) == []
