"""Web twins that never destroy what is not theirs: captions and names with markup read back
literally in Chromium (the page, and Chromium's own WebVTT parser), and the twin written through
safe_write (a failure or SIGTERM leaves both previous files and no temporary)."""

import json
import math
import signal
import subprocess
import sys
from pathlib import Path

import bpy
import pytest

from qd_addon import safe_write
from qd_addon.exports import web_twin
from qd_addon.pipeline import render as render_movie
from qd_addon.presentation import captions
from tests.pipeline.conftest import snapshot, temporaries

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "render_movie.py"
TINY = ["--resolution", "64x36", "--fps", "5"]  # few frames, the same cues
MARKUP = "<!--<script> a & b <i>c</i> --> </script>"
CHROMIUM_CUES = """new Promise((done, fail) => {
  const video = document.createElement('video'), track = document.createElement('track');
  track.kind = 'captions';
  track.src = URL.createObjectURL(new Blob([%s], {type: 'text/vtt'}));
  track.addEventListener('load', () => done([...track.track.cues].map((cue) => cue.getCueAsHTML().textContent)));
  track.addEventListener('error', () => fail(new Error('the track did not load')));
  video.append(track);
  document.body.append(video);
  track.track.mode = 'hidden';
})"""


def run(*arguments):
    return render_movie.main([*TINY, *map(str, arguments)])


def shown_caption(browser, path, text):
    """The page's caption at the first frame of the cue whose text is ``text``."""
    state = web_twin.read_page(path.read_text(encoding="utf-8"))[2]
    cue = next(
        cue
        for cue in captions.parse_subtitles(captions.subtitle_file(path, ".vtt").read_text(encoding="utf-8"))
        if cue.text == text
    )
    frame = state["frame_start"] + math.ceil(cue.start * state["fps"] / 1000)
    browser.evaluate(f"window.qd.setFrame({frame})")
    return browser.evaluate("window.qd.caption()")


def test_a_caption_with_markup_shows_literally_in_the_page_and_in_chromiums_parser(browser, tmp_path):
    out = tmp_path / "m.html"
    assert run("--program", f'"{MARKUP}" i', "--out", out) == 0
    browser.events.clear()
    browser.open(out.as_uri())
    assert browser.console_errors() == []
    assert shown_caption(browser, out, MARKUP) == MARKUP
    vtt = captions.subtitle_file(out, ".vtt").read_text(encoding="utf-8")
    assert MARKUP in browser.evaluate(CHROMIUM_CUES % json.dumps(vtt))


def test_a_belt_named_with_markup_exports_from_the_add_on(browser, tmp_path):
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    assert bpy.ops.qd.add_demonstrator() == {"FINISHED"}
    bpy.context.active_object.name = MARKUP
    scene.name = MARKUP
    assert bpy.ops.qd.run_program(program="i") == {"FINISHED"}
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(camera)
    camera.location, camera.rotation_euler, scene.camera = (0.0, -4.0, 0.5), (1.5, 0.0, 0.0), camera
    out = tmp_path / "twin.html"
    assert bpy.ops.qd.export_web_twin(filepath=str(out)) == {"FINISHED"}
    browser.events.clear()
    browser.open(out.as_uri())
    assert browser.console_errors() == []
    assert browser.evaluate("document.title") == f"qd: {MARKUP}"
    assert web_twin.read_page(out.read_text(encoding="utf-8"))[2]["belts"] == [MARKUP]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["captions", "twin.html"]
    assert [p.name for p in (tmp_path / "captions").iterdir()] == ["twin.vtt"]


@pytest.fixture
def previous_twin(tmp_path):
    out = tmp_path / "t.html"
    assert run("--program", "i", "--out", out) == 0
    return out, (snapshot(out), snapshot(captions.subtitle_file(out, ".vtt")))


def test_a_failure_after_the_page_is_written_keeps_both_previous_files(previous_twin, capsys, monkeypatch):
    out, before = previous_twin
    made = safe_write.temporary

    def full_for_captions(final, *arguments, **keywords):
        if final.suffix == ".vtt":
            raise OSError(28, "No space left on device")
        return made(final, *arguments, **keywords)

    monkeypatch.setattr(safe_write, "temporary", full_for_captions)
    capsys.readouterr()
    assert run("--program", "j", "--out", out) == 1
    assert capsys.readouterr().err.strip() == (
        f"render_movie.py: failed: cannot write {captions.subtitle_file(out, '.vtt')}: No space left on device"
    )
    assert (snapshot(out), snapshot(captions.subtitle_file(out, ".vtt"))) == before and temporaries(
        out.parent
    ) == [] == temporaries(out.parent / "captions")


def test_sigterm_while_the_twin_is_made_leaves_both_previous_files_and_no_temporary(previous_twin):
    out, before = previous_twin
    process = subprocess.Popen(
        [sys.executable, str(SCRIPT), *TINY, "--program", "i j k", "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    for line in process.stdout:
        if line.startswith("baking the web twin"):
            break
    process.send_signal(signal.SIGTERM)
    process.communicate(timeout=60)
    assert process.returncode == 143
    assert (snapshot(out), snapshot(captions.subtitle_file(out, ".vtt"))) == before and temporaries(
        out.parent
    ) == [] == temporaries(out.parent / "captions")


def test_the_gltf_exporters_log_is_hidden_without_verbose(tmp_path, capfd):
    assert run("--program", "i", "--out", tmp_path / "t.html") == 0
    printed = capfd.readouterr()
    assert "INFO" not in printed.out + printed.err
    assert printed.out.splitlines()[-1].startswith("wrote the web twin")
