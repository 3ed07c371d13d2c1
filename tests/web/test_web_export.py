"""Writing twins: the CLI (--out x.html) for every preset and its bad input, and the add-on's
Export Web Twin operator, which leaves the scene as it was."""

import gzip
import subprocess
from pathlib import Path

import bpy
import numpy as np
import pytest

from qd_addon.exports import web_twin
from qd_addon.pipeline import render as render_movie
from qd_addon.pipeline.presets import PRESETS
from qd_addon.presentation import captions

REPO = Path(__file__).resolve().parents[2]
TINY = ["--resolution", "64x36"]
LONG = "i j k i j k i j k i j k i j k"  # the belt needs more morph targets than one mesh of the twin may have


def run(*arguments):
    return render_movie.main([*TINY, *map(str, arguments)])


@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_every_preset_writes_a_twin_that_reads_back(tmp_path, preset):
    out = tmp_path / f"{preset}.html"
    assert run("--program", preset, "--out", out) == 0
    state = web_twin.verify(out, bpy.context.scene.frame_end - bpy.context.scene.frame_start + 1)
    assert all(count <= web_twin.MAX_TARGETS for count in state["targets"].values())
    assert captions.parse_subtitles(captions.subtitle_file(out, ".vtt").read_text(encoding="utf-8"))
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["captions", out.name])
    assert [p.name for p in (tmp_path / "captions").iterdir()] == [captions.subtitle_file(out, ".vtt").name]


def test_a_long_program_is_split_over_copies_of_the_belt_each_shown_in_its_time(tmp_path):
    out = tmp_path / "long.html"
    assert run("--program", LONG, "--out", out) == 0
    state = web_twin.verify(out, bpy.context.scene.frame_end - bpy.context.scene.frame_start + 1)
    belt_copies = [copy for copy, name in state["nodes"].items() if name.startswith("QD Belt")]
    assert len(belt_copies) >= 2 and all(state["targets"][copy] <= web_twin.MAX_TARGETS for copy in belt_copies)
    runs = [state["keyframes"][copy] for copy in belt_copies]
    assert all(a[-1] == b[0] for a, b in zip(runs, runs[1:]))  # each run starts where the one before ends


def test_a_program_too_long_to_export_is_refused_and_the_old_twin_kept(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(web_twin, "MAX_CHUNKS", 1)
    out = tmp_path / "lesson.html"
    out.write_text("the previous twin")
    assert run("--program", LONG, "--out", out) == 2
    message = capsys.readouterr().err.strip().splitlines()
    assert len(message) == 1 and f"of {web_twin.MAX_TARGETS} each" in message[0] and "morph targets" in message[0]
    assert out.read_text() == "the previous twin"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lesson.html"]


def test_bad_paths_are_refused_before_anything_is_built(tmp_path, capsys):
    assert run("--out", tmp_path / "lesson.htm") == 2
    assert "expected a .mp4, .png or .html file" in capsys.readouterr().err
    assert run("--frames", "1:10", "--out", tmp_path / "lesson.html") == 2
    assert "a web twin" in capsys.readouterr().err and not list(tmp_path.iterdir())
    (tmp_path / "folder.html").mkdir()
    assert run("--out", tmp_path / "folder.html") == 2
    assert "is a folder, not a file this run writes" in capsys.readouterr().err


def test_the_vendored_three_js_is_what_npm_serves_under_its_pinned_integrity(tmp_path):
    """scripts/vendor_three.sh re-creates the vendored files from the npm tarball whose sha512 it
    checks against the pin: the same modules, byte for byte, and the same licence."""
    fresh = tmp_path / "three"
    result = subprocess.run(
        ["bash", str(REPO / "scripts" / "vendor_three.sh"), str(fresh)], capture_output=True, text=True, timeout=600
    )
    assert result.returncode == 0, result.stderr
    vendored = web_twin.THREE_FOLDER
    assert sorted(p.relative_to(fresh) for p in fresh.rglob("*") if p.is_file()) == sorted(
        p.relative_to(vendored) for p in vendored.rglob("*") if p.is_file()
    )
    for path, _ in web_twin.THREE_MODULES.values():
        assert gzip.decompress((fresh / f"{path}.gz").read_bytes()) == gzip.decompress(
            (vendored / f"{path}.gz").read_bytes()
        ), path
    assert (fresh / "LICENSE").read_bytes() == (vendored / "LICENSE").read_bytes()
    assert web_twin.three_problem(fresh) is None


def _demonstrator_scene():
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    assert bpy.ops.qd.add_demonstrator() == {"FINISHED"}
    assert bpy.ops.qd.run_program(program="i j") == {"FINISHED"}
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(camera)
    camera.location, camera.rotation_euler = (0.0, -4.0, 0.5), (1.5, 0.0, 0.0)
    return scene, camera


def _contents():
    return {
        kind: sorted(item.name for item in getattr(bpy.data, kind))
        for kind in ("objects", "meshes", "actions", "collections", "shape_keys", "materials")
    }


def test_the_operator_writes_a_twin_and_leaves_the_scene_as_it_was(tmp_path):
    scene, camera = _demonstrator_scene()
    scene.frame_set(7)
    selected = [obj.name for obj in bpy.context.selected_objects]
    scene.camera = camera
    before = _contents()
    out = tmp_path / "twin.html"
    assert bpy.ops.qd.export_web_twin(filepath=str(out)) == {"FINISHED"}
    state = web_twin.verify(out, scene.frame_end - scene.frame_start + 1)
    assert state["states"]["QD Belt"][-1]["q"] == pytest.approx([0.0, 0.0, 0.0, 1.0], abs=1e-6)  # i j = k
    assert _contents() == before and scene.frame_current == 7
    assert sorted(obj.name for obj in bpy.context.selected_objects) == sorted(selected)


def test_the_operator_refuses_another_suffix_and_writes_nothing(tmp_path):
    scene, camera = _demonstrator_scene()
    scene.camera = camera
    with pytest.raises(RuntimeError, match="a web twin is an .html file"):  # reported as an error: CANCELLED
        bpy.ops.qd.export_web_twin(filepath=str(tmp_path / "twin.txt"))
    assert list(Path(tmp_path).iterdir()) == []


def test_the_exported_page_plays_and_is_taken_over_at_the_scenes_pace(browser, tmp_path):
    """File > Export's page is the lesson page: it steps to the held states of the scene's keys,
    and taken over at i j = k, the key i moves the tag as the core does from that state, at the
    pace the add-on keys with (timeline.pace_of)."""
    from qd_addon import timeline
    from qd_addon.core.demonstrator import Demonstrator
    from qd_addon.presentation import program

    scene, camera = _demonstrator_scene()
    scene.camera = camera
    out = tmp_path / "twin.html"
    assert bpy.ops.qd.export_web_twin(filepath=str(out)) == {"FINISHED"}
    state = web_twin.verify(out, scene.frame_end - scene.frame_start + 1)
    belt = bpy.data.objects["QD Belt"]
    assert state["live"]["pace"]["multiply_seconds"] == timeline.pace_of(belt, scene).multiply_seconds
    browser.events.clear()
    browser.open(out.as_uri())
    holds = browser.evaluate("window.qd.lesson.holds()")
    assert len(holds) == len(state["holds"]) >= 2
    browser.evaluate(f"window.qd.lesson.seek({holds[-1]['start']})")
    shown = browser.evaluate("window.qd.live.run('i').then(() => window.qd.lesson.state())")
    w = state["states"]["QD Belt"][-1]["w"]
    final = program.run_program(Demonstrator.from_geodesic(w), "i")[-1]
    np.testing.assert_allclose(shown["q"], final.q, atol=1e-6)
    np.testing.assert_allclose(shown["w"], final.w, atol=1e-6)
    assert browser.console_errors() == []
