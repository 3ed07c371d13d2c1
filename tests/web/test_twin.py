"""The web twin in a real browser (headless Chromium): it loads cleanly, shows the movie's frames,
readout and captions at the movie's times, and its controls move through the animation."""

import re

import numpy as np

from qd_addon.exports import web_twin
from qd_addon.pipeline import readout_glyphs as movie_readout
from qd_addon.presentation import captions, typeset
from tests.web.conftest import SIZE, frames_to_check, inset_backdrop, iou, page_mask, twin_state

MAX_BYTES = 10_000_000


def test_the_page_loads_with_no_console_error(browser, twin):
    browser.events.clear()
    browser.open(twin.url)
    assert browser.evaluate("window.qd.frame()") == twin.scene.frame_start
    assert browser.evaluate("document.querySelector('canvas').width") == SIZE[0]
    assert browser.console_errors() == []


def test_the_twin_is_one_file_that_loads_nothing(twin):
    html = twin.path.read_text(encoding="utf-8")
    assert not re.search(r"""(src|href)\s*=\s*["'](https?:)?//""", html)
    assert not re.search(r"""from\s+["']https?:""", html)
    assert twin.path.stat().st_size <= MAX_BYTES
    assert twin.written == [twin.path, captions.subtitle_file(twin.path, ".vtt")]
    assert not list(twin.path.parent.glob(".*partial*"))


def test_the_silhouette_matches_blenders_render_of_each_frame(browser, twin, tmp_path):
    browser.open(twin.url + "#mask")
    scores, frames = {}, frames_to_check(twin)
    for frame in frames[::2] + frames[1::2][::-1]:  # forwards, then back: posing does not depend on the past
        expected = twin.blender_mask(frame, tmp_path)
        assert 0.005 < expected.mean() < 0.5  # the belt is in view, and not the whole image
        scores[frame] = iou(page_mask(browser, twin, frame, tmp_path), expected)
    assert min(scores.values()) >= 0.9, scores


def test_scrubbing_shows_that_frame_and_not_another(browser, twin, tmp_path):
    first, last = twin.scene.frame_start, twin.scene.frame_end
    frame = (first + last) // 3
    browser.open(twin.url + "#mask")
    browser.evaluate(
        f"(() => {{ const s = document.getElementById('scrub'); s.value = {frame}; "
        "s.dispatchEvent(new Event('input')); })()"
    )
    assert browser.evaluate("window.qd.frame()") == frame
    shown = browser.screenshot(str(tmp_path / "scrubbed.png"))
    from tests.pipeline.conftest import read_png

    mask = read_png(shown)[..., 0] > 0.5
    assert iou(mask, twin.blender_mask(frame, tmp_path)) >= 0.9
    distant = first if frame - first > last - frame else last
    belt = twin_state(twin)["states"].get("QD Belt")
    if belt:  # the frame whose belt differs most from this one's (a lesson comes back to 1 often)
        w = np.array([entry["w"] for entry in belt])
        distant = first + int(np.argmax(np.linalg.norm(w - w[frame - first], axis=1)))
    assert iou(mask, twin.blender_mask(distant, tmp_path)) < 0.9  # the comparison tells frames apart


def test_the_readout_is_the_movies(browser, twin):
    """The page prints what the movie's readout objects show: both lines for one belt, q for each of several."""
    browser.open(twin.url)
    displays = movie_readout.readouts(twin.scene)
    assert len(displays) == len(twin_state(twin)["belts"]) >= 1
    for frame in frames_to_check(twin):
        twin.scene.frame_set(frame)
        browser.evaluate(f"window.qd.setFrame({frame})")
        movie = "\n".join(movie_readout.text_of(display) for display, _ in displays)
        assert browser.evaluate("window.qd.readout()") == movie
        assert movie.startswith("q = ")


def test_captions_change_at_the_cue_times(browser, twin):
    html = twin.path.read_text(encoding="utf-8")
    cues = captions.parse_subtitles(web_twin.read_page(html)[3])
    assert cues == captions.parse_subtitles(captions.subtitle_file(twin.path, ".vtt").read_text(encoding="utf-8"))
    assert len(cues) >= 2
    state = twin_state(twin)
    first, fps = state["frame_start"], state["fps"]
    browser.open(twin.url)
    for before, cue in zip([None, *cues], cues):
        frame = next(f for f in range(first, state["frame_end"] + 1) if round((f - first) * 1000 / fps) >= cue.start)
        browser.evaluate(f"window.qd.setFrame({frame})")
        assert browser.evaluate("window.qd.caption()") == cue.text
        if before is not None and frame > first:
            browser.evaluate(f"window.qd.setFrame({frame - 1})")
            assert browser.evaluate("window.qd.caption()") == before.text


def test_next_state_steps_to_each_state_held(browser, twin):
    """Next visits the start of each held state in turn and then stays; previous goes back one."""
    state = twin_state(twin)
    browser.open(twin.url)
    visited = [browser.evaluate("window.qd.frame()")]
    for _ in state["holds"]:
        browser.evaluate("document.getElementById('next').click()")
        visited.append(browser.evaluate("window.qd.frame()"))
    starts = [start for start, _ in state["holds"]]
    assert visited == starts + [starts[-1]] and starts[0] == state["frame_start"]
    assert set(starts[1:]) <= set(state["stops"])  # each reached where a still stretch starts
    if "QD Belt" in state["states"]:  # each hold's frames repeat its first: q does not change
        q = np.array([s["q"] for s in state["states"]["QD Belt"]])
        for start, end in state["holds"]:
            np.testing.assert_allclose(q[end - state["frame_start"]], q[start - state["frame_start"]], atol=1e-9)
    browser.evaluate("document.getElementById('previous').click()")
    assert browser.evaluate("window.qd.frame()") == starts[-2]


PLAY_FOR = """new Promise(done => {
  const play = document.getElementById('play'), start = performance.now(), from = window.qd.frame();
  play.click();
  setTimeout(() => { play.click(); done([(performance.now() - start) / 1000, window.qd.frame() - from]); }, MS);
})"""


def test_play_pause_and_speed(browser, twin):
    """Playing advances the frame at the frame rate times the speed (to within the browser's
    frame times); pausing holds it."""
    fps = twin_state(twin)["fps"]
    browser.open(twin.url)
    for speed in (1, 2):
        browser.evaluate(
            f"(() => {{ const s = document.getElementById('speed'); s.value = '{speed}'; "
            "s.dispatchEvent(new Event('change')); })()"
        )
        seconds, played = browser.evaluate(PLAY_FOR.replace("MS", "600"))
        expected = seconds * fps * speed
        assert abs(played - expected) <= 0.25 * expected + 3, (speed, seconds, played)
        paused = browser.evaluate("window.qd.frame()")
        browser.evaluate("new Promise(done => setTimeout(done, 300))")
        assert browser.evaluate("window.qd.frame()") == paused
        assert browser.evaluate("document.getElementById('play').textContent") == "play"


def test_dragging_orbits_and_the_wheel_zooms(browser, twin, tmp_path):
    from tests.pipeline.conftest import read_png

    browser.open(twin.url + "#mask")
    frame = frames_to_check(twin)[-2]
    browser.evaluate(f"window.qd.setFrame({frame})")
    before = read_png(browser.screenshot(str(tmp_path / "before.png")))[..., 0] > 0.5
    x, y = SIZE[0] // 2, SIZE[1] // 2
    browser.call("Input.dispatchMouseEvent", type="mousePressed", x=x, y=y, button="left", clickCount=1)
    for n in range(1, 11):
        browser.call("Input.dispatchMouseEvent", type="mouseMoved", x=x + 8 * n, y=y, button="left", buttons=1)
    browser.call("Input.dispatchMouseEvent", type="mouseReleased", x=x + 80, y=y, button="left", clickCount=1)
    browser.evaluate("new Promise(done => requestAnimationFrame(() => requestAnimationFrame(done)))")
    turned = read_png(browser.screenshot(str(tmp_path / "turned.png")))[..., 0] > 0.5
    assert iou(before, turned) < 0.8
    browser.call("Input.dispatchMouseEvent", type="mouseWheel", x=x, y=y, deltaX=0, deltaY=-300)
    browser.evaluate("new Promise(done => requestAnimationFrame(() => requestAnimationFrame(done)))")
    zoomed = read_png(browser.screenshot(str(tmp_path / "zoomed.png")))[..., 0] > 0.5
    assert zoomed.sum() > 1.2 * turned.sum()  # nearer: the silhouette grows


def test_at_1280x720_the_twin_shows_the_inset_the_typeset_readout_and_large_captions(twin, tmp_path):
    """The page uses the width (view and side panel), the captions are at least 24 px, the readout
    is typeset.readout's glyphs with i, j, k in three colours, and the view's corner holds the tag
    inset: its backdrop round the tag's plate (one belt: fig2, the tour)."""
    from tests.web.browser import Browser

    state = twin_state(twin)
    wide = Browser(1280, 720)
    try:
        wide.open(twin.url)
        frame = state["stops"][len(state["stops"]) // 2]
        wide.evaluate(f"window.qd.setFrame({frame})")
        wide.evaluate("new Promise(done => requestAnimationFrame(() => requestAnimationFrame(done)))")
        size = wide.evaluate("parseFloat(getComputedStyle(document.getElementById('caption')).fontSize)")
        assert size >= 24
        view, panel = wide.evaluate(
            "['view', 'panel'].map(id => document.getElementById(id).getBoundingClientRect().width)"
        )
        assert view + panel >= 1270 and panel >= 250
        assert wide.console_errors() == []
        if len(state["belts"]) != 1:
            return
        glyphs = wide.evaluate(
            "Array.from(document.querySelectorAll('#typeset text')).map(t => [t.textContent, "
            "t.getAttribute('font-weight'), getComputedStyle(t).fill])"
        )
        w = state["states"][state["belts"][0]][frame - state["frame_start"]]["w"]
        assert [g[0] for g in glyphs] == [g.character for g in typeset.readout(w)]
        assert len({fill for character, weight, fill in glyphs if weight == "bold"}) == 3
        assert (
            0.3 < inset_backdrop(wide, tmp_path, state["inset"]["backdrop"], corner="bottom") < 0.95
        )  # the backdrop, and the tag on it
    finally:
        wide.close()


def test_one_demonstrator_is_taken_over_by_its_keys_and_several_are_not(browser, twin):
    """A key pressed on a lesson of one belt takes it over (fig2 has three: it plays and steps,
    and says why it is not taken over)."""
    from tests.web.conftest import key

    state = twin_state(twin)
    browser.open(twin.url)
    key(browser, "i")
    shown = browser.evaluate("window.qd.lesson.idle()")
    if len(state["belts"]) == 1:
        assert shown["live"] and state["live"] is not None
        assert browser.evaluate("document.getElementById('resume').disabled") is False
    else:
        assert not shown["live"] and state["live"] is None
        assert "more than one demonstrator" in browser.evaluate("document.getElementById('status').textContent")
        assert browser.evaluate("getComputedStyle(document.getElementById('keys')).display") == "none"
