"""The lesson page (--out x.html) in headless Chromium, driven by real key events and clicks: it
plays the lesson with its narration's sound in time, the viewer pauses and takes over from the
state shown (w and all) and resumes, steps between the held states, and every function is at
hand from the keyboard; its layout at 1280x720 and 600x900, measured on the elements' boxes."""

import math
import time
from pathlib import Path

import numpy as np
import pytest

from qd_addon.core.demonstrator import Demonstrator
from qd_addon.exports import web_twin
from qd_addon.pipeline import render
from qd_addon.presentation import captions, pacing, program, typeset
from tests.pipeline.conftest import read_png
from tests.pipeline.test_narration import PROGRAM as NARRATED
from tests.pipeline.test_narration import recording  # noqa: F401 - the fixture, for this module
from tests.web.browser import Browser
from tests.web.conftest import RESOLUTION, SIZE, Scene, assert_shows_readout, click, iou, key, settle, shown_readout

ROOT = Path(__file__).resolve().parents[2]
#: A lesson with both ways to -1 (k k, and i i after a reset), a trick, a hold past -1 and captions
#: written before and after moves.
LESSON = 'k k ="k k = -1: a full twist" trick reset i i "a flip" j hold:k:270 reset'
MAX_PAGE_BYTES = 8_000_000  # the tour's page (issue 37)
SYNC = 0.1  # seconds between the sound and the animation, playing and after a seek


def build(folder, name, *arguments):
    out = Path(folder) / f"{name}.html"
    assert render.main(["--resolution", "1280x720", *map(str, arguments), "--out", str(out)]) == 0
    return out


class Page:
    """A written lesson page: its path, URL, state and captions as Python reads them back."""

    def __init__(self, path):
        self.path, self.url = path, path.as_uri()
        html = path.read_text(encoding="utf-8")
        self.state = web_twin.read_page(html)[2]
        self.cues = captions.parse_subtitles(web_twin.read_page(html)[3])
        self.first, self.fps = self.state["frame_start"], self.state["fps"]

    def at(self, seconds):
        """The lesson's state (w, q) at ``seconds``, as the page's data holds it."""
        frame = min(self.state["frame_end"], self.first + math.floor(seconds * self.fps + 1e-6))
        return self.state["states"][self.state["belts"][0]][frame - self.first]

    def cue(self, seconds):
        milliseconds = round((math.floor(seconds * self.fps + 1e-6)) * 1000 / self.fps)
        return next((c.text for c in self.cues if c.start <= milliseconds < c.end), "")


@pytest.fixture(scope="module")
def lesson(tmp_path_factory):
    return Page(build(tmp_path_factory.mktemp("lesson"), "lesson", "--program", LESSON))


@pytest.fixture(scope="module")
def tour(tmp_path_factory):
    return Page(build(tmp_path_factory.mktemp("tour"), "tour"))


@pytest.fixture(scope="module")
def narrated(tmp_path_factory, recording):  # noqa: F811 - the fixture
    folder, _, seconds = recording
    out = build(
        tmp_path_factory.mktemp("narrated"),
        "narrated",
        "--program",
        NARRATED,
        "--narration",
        folder / "narration.vtt",
        "--audio",
        folder / "voice.wav",
    )
    return Page(out), seconds


@pytest.fixture(scope="module")
def narrow():
    started = Browser(600, 900)
    yield started
    started.close()


def state(browser):
    return browser.evaluate("window.qd.lesson.state()")


def played_past(browser, seconds):
    """Wait (however slowly the page draws) until the lesson has played past ``seconds``."""
    return browser.evaluate(
        "new Promise(done => { const look = () => { const s = window.qd.lesson.state(); "
        f"if (s.time > {seconds}) done(s); else setTimeout(look, 20); }}; look(); }})"
    )


def lesson_timeline():
    """LESSON's timeline as the page's lesson is keyed: each caption held long enough to read."""
    return captions.readable(pacing.schedule(program.parse(LESSON), pacing.Pace()))


def holds_in_seconds(timeline):
    """The lesson timeline's held states [start, end) in seconds: from each state reached (pacing's
    segments) until the tag moves again (the still frames before a move, over which its caption
    is read, hold the state before it)."""
    spans, moving = [], timeline.distinct()
    for segment in timeline.segments:
        end = segment.still + 1
        while end < timeline.frames and not moving[end]:
            end += 1
        start, end = segment.still / timeline.pace.fps, end / timeline.pace.fps
        if spans and start <= spans[-1][1] + 1e-9:
            spans[-1][1] = max(spans[-1][1], end)
        elif end > start:
            spans.append([start, end])
    return spans


# --- loading, the API ---------------------------------------------------------------------------


def test_a_loading_notice_shows_until_the_lesson_can_play(wide, lesson, tmp_path):
    wide.call("Emulation.setScriptExecutionDisabled", value=True)
    try:
        wide.call("Page.navigate", url="about:blank")
        wide.call("Page.navigate", url=lesson.url)
        for _ in range(600):  # until the page is parsed (its scripts never run)
            if wide.evaluate("[location.href, document.readyState]") == [lesson.url, "complete"]:
                break
            time.sleep(0.1)
        shown = wide.evaluate("getComputedStyle(document.getElementById('loading')).display")
        words = wide.evaluate("document.getElementById('loading').textContent")
    finally:
        wide.call("Emulation.setScriptExecutionDisabled", value=False)
    assert shown != "none" and words.startswith("Loading the lesson")
    wide.call("Emulation.setCPUThrottlingRate", rate=8)  # the page's own loading, slowed to be seen
    try:
        wide.call("Page.navigate", url="about:blank")
        wide.call("Page.navigate", url=lesson.url)
        samples = wide.evaluate(
            "new Promise(done => { const seen = []; const look = () => { const notice = document.getElementById('loading'); "
            "const ready = document.body !== null && document.body.classList.contains('ready'); "
            "if (notice) seen.push([getComputedStyle(notice).display !== 'none', ready]); "
            "if (ready || seen.length > 4000) done(seen); else setTimeout(look, 5); }; look(); })"
        )
    finally:
        wide.call("Emulation.setCPUThrottlingRate", rate=1)
    assert samples[0] == [True, False] and samples[-1] == [False, True]
    assert all(visible != ready for visible, ready in samples)  # shown exactly while not ready
    assert wide.evaluate("document.getElementById('stage').getAttribute('aria-busy')") == "false"


def test_the_lessons_api_plays_pauses_seeks_steps_and_takes_over(wide, lesson):
    wide.events.clear()
    wide.open(lesson.url)
    api = wide.evaluate("Object.keys(window.qd.lesson).sort()")
    assert api == sorted(["ready", "play", "pause", "seek", "resume", "next", "previous", "holds", "idle", "state"])
    assert sorted(state(wide)) == ["frame", "live", "q", "time", "w"]
    timeline = lesson_timeline()
    found = wide.evaluate("window.qd.lesson.holds()")
    expected = holds_in_seconds(timeline)
    np.testing.assert_allclose([[h["start"], h["end"]] for h in found][:-1], expected[:-1], atol=1e-9)
    assert found[-1]["start"] == pytest.approx(expected[-1][0])
    wide.call("Runtime.evaluate", expression="window.qd.lesson.play()", awaitPromise=True, userGesture=True)
    assert not played_past(wide, 0.2)["live"]
    paused = wide.evaluate("window.qd.lesson.pause()")
    wide.evaluate("new Promise(done => setTimeout(done, 300))")
    assert state(wide)["time"] == paused["time"]
    at = wide.evaluate("window.qd.lesson.seek(4.25)")
    assert at["time"] == 4.25 and at["frame"] == lesson.first + math.floor(4.25 * lesson.fps)
    np.testing.assert_allclose(at["w"], lesson.at(4.25)["w"])
    assert wide.evaluate("window.qd.lesson.next()")["time"] == pytest.approx(
        next(h[0] for h in expected if h[0] > 4.25)
    )
    taken = wide.evaluate("window.qd.live.run('i').then(() => window.qd.lesson.state())")
    assert taken["live"] and taken["time"] == pytest.approx(next(h[0] for h in expected if h[0] > 4.25))
    assert wide.evaluate("window.qd.lesson.idle()")["live"]
    with pytest.raises(RuntimeError, match="program token 1 'pause:1_0': the pause '1_0' is not a number"):
        wide.evaluate("window.qd.live.run('pause:1_0')")  # the language's own message, as the command line's
    assert wide.console_errors() == []


# --- the sound in time --------------------------------------------------------------------------


def sound_and_frame(browser, before=""):
    """The media element's time and the time of the frame the page shows, read together (after
    the statement ``before``, in the same turn of the page's event loop)."""
    return browser.evaluate(
        f"(() => {{ {before}; const s = window.qd.sound(), st = window.qd.lesson.state(); "
        "return [s.currentTime, st.frame, s.paused, st.time]; })()"
    )


def test_the_narrations_sound_keeps_time_with_the_animation_playing_and_after_each_seek(narrated):
    """Each frame drawn while the sound plays is the frame of the media element's currentTime at
    that moment, to within SYNC (the frame's own 1/fps included), from the start, across seeks
    forwards and back while playing, and paused; the sound plays at its own speed meanwhile. The
    page is read at 320x180 (software WebGL draws a frame there in tens of milliseconds)."""
    page, seconds = narrated
    browser = Browser(*SIZE)
    try:
        browser.open(page.url)
        assert browser.evaluate("window.qd.sound().duration") == pytest.approx(seconds, abs=0.1)
        key(browser, " ")  # a real key press starts the sound (the browser asks for one)
        drawn, sampled, times = [], [], []
        for _ in range(10):
            browser.evaluate("new Promise(done => setTimeout(done, 150))")
            sound, frame, paused, _ = sound_and_frame(browser)
            assert not paused
            sampled.append(abs((frame - page.first) / page.fps - sound))
            times.append(sound)
        assert times[-1] - times[0] > 1.0  # the sound plays, at about its own speed
        drawn += browser.evaluate("window.qd.drawn()")
        for target in (0.5, 0.75 * seconds, 0.35 * seconds, seconds - 0.6, 0.15 * seconds):
            sound, frame, paused, _ = sound_and_frame(browser, f"window.qd.lesson.seek({target})")
            assert sound == pytest.approx(target, abs=0.01) and (frame - page.first) / page.fps <= target
            sampled.append(abs((frame - page.first) / page.fps - sound))
            drawn += browser.evaluate(  # the frames drawn after the seek, however slowly the page draws
                "new Promise(done => { const seen = []; const look = () => { seen.push(...window.qd.drawn()); "
                "if (seen.filter(d => !d[3]).length >= 6 || window.qd.sound().ended) done(seen); "
                "else setTimeout(look, 30); }; look(); })"
            )
            sound, frame, paused, _ = sound_and_frame(browser)
            sampled.append(abs((frame - page.first) / page.fps - sound))
        browser.evaluate("window.qd.lesson.pause()")
        sound, frame, paused, shown = sound_and_frame(browser, "window.qd.lesson.seek(3.3)")
        assert paused and sound == pytest.approx(3.3, abs=1e-3) and shown == 3.3
        drawn += browser.evaluate("window.qd.drawn()")
        gaps = browser.evaluate(
            "new Promise(done => { const gaps = []; let last = performance.now(); const step = (now) => { "
            "gaps.push(now - last); last = now; if (gaps.length < 20) requestAnimationFrame(step); else done(gaps); }; "
            "requestAnimationFrame(step); })"
        )
    finally:
        browser.close()
    playing = [abs(heard - seen) for heard, seen, _, paused in drawn if not paused]
    assert len(playing) >= 20
    print(
        f"sound against the frame drawn: largest {max(playing):.3f} s, mean {np.mean(playing):.3f} s of "
        f"{len(playing)} frames; sampled between frames: largest {max(sampled):.3f} s; frames drawn every "
        f"{np.median(gaps):.0f} ms (longest {max(gaps):.0f})"
    )
    assert max(playing) <= SYNC
    assert max(abs(heard - seen) for heard, seen, _, _ in drawn) <= SYNC


def test_the_narration_is_shown_under_the_captions_at_its_cues(wide, narrated, recording):  # noqa: F811
    page, _ = narrated
    _, cues, _ = recording
    wide.open(page.url)
    for cue in cues:
        wide.evaluate(f"window.qd.lesson.seek({(cue.start + cue.end) / 2000})")
        assert wide.evaluate("document.getElementById('subtitle').textContent") == cue.text
    wide.evaluate(f"window.qd.lesson.seek({cues[0].end / 1000 + 0.05})")  # between two cues: none
    assert wide.evaluate("document.getElementById('subtitle').textContent") == ""


# --- pause and take over ------------------------------------------------------------------------


def core_after(w, moves):
    """The Python core's state after ``moves`` from the state with geodesic w (the twist carried)."""
    demonstrator = Demonstrator.from_geodesic(w)
    states = program.run_program(demonstrator, moves)
    return (states[-1].q, states[-1].w) if states else (demonstrator.q, demonstrator.w)


def test_paused_keys_take_over_from_the_state_shown_and_resume_goes_back(wide, lesson):
    """At -1 after k k (w = pi k) and after i i (w = pi i) the same key gives what the core gives
    from each w: the page carries w, not q alone; shift is the minus; the belt trick, reset and
    hold act; Resume returns to the lesson's time and state and plays on."""
    wide.events.clear()
    wide.open(lesson.url)
    timeline = lesson_timeline()
    holds = holds_in_seconds(timeline)
    at_minus_one = [
        h[0] + 0.2 for h in holds if captions.state_name(lesson.at(h[0] + 0.2)["q"]) == captions.MINUS + "1"
    ]
    assert len(at_minus_one) >= 2
    results = []
    for seconds in (at_minus_one[0], at_minus_one[-1]):  # k k, then i i
        wide.evaluate(f"window.qd.lesson.seek({seconds})")
        start = lesson.at(seconds)["w"]
        key(wide, "t")  # the belt trick at -1: the twist reversed, about the axis the lesson's w has
        shown = wide.evaluate("window.qd.lesson.idle()")
        q, w = core_after(start, "trick")
        np.testing.assert_allclose(shown["q"], q, atol=1e-6)
        np.testing.assert_allclose(shown["w"], w, atol=1e-6)
        np.testing.assert_allclose(shown["w"], -np.array(start), atol=1e-5)
        assert shown["live"] and shown["time"] == pytest.approx(seconds)
        results.append(shown["w"])
        key(wide, "Escape")  # back to the lesson, playing on
        back = state(wide)
        assert not back["live"] and back["time"] >= seconds
        wide.evaluate("window.qd.lesson.pause()")
    assert np.linalg.norm(np.subtract(*results)) > 1  # the two -1s are different states of the belt
    seconds = at_minus_one[0]
    wide.evaluate(f"window.qd.lesson.seek({seconds})")
    for name, shift in (("j", False), ("k", True)):  # j, then shift+K: -k
        key(wide, name, shift)
    shown = wide.evaluate("window.qd.lesson.idle()")
    q, w = core_after(lesson.at(seconds)["w"], "j -k")
    np.testing.assert_allclose(shown["q"], q, atol=1e-6)
    np.testing.assert_allclose(shown["w"], w, atol=1e-6)
    key(wide, "r")
    assert wide.evaluate("window.qd.lesson.idle()")["w"] == [0, 0, 0]
    wide.evaluate(
        "(() => { document.getElementById('hold-axis').value = '-i'; document.getElementById('hold-degrees').value = '450'; })()"
    )
    click(wide, '[data-move="hold"]')
    shown = wide.evaluate("window.qd.lesson.idle()")
    np.testing.assert_allclose(shown["q"], core_after([0, 0, 0], "hold:-i:450")[0], atol=1e-6)
    click(wide, "#resume")
    back = state(wide)
    assert not back["live"] and back["time"] == pytest.approx(seconds, abs=0.05)
    np.testing.assert_allclose(back["w"], lesson.at(back["time"])["w"], atol=1e-9)
    played_past(wide, seconds + 0.1)  # playing on from there
    assert wide.console_errors() == []


def test_taking_over_mid_move_starts_from_the_frame_shown(wide, lesson):
    wide.open(lesson.url)
    line = lesson_timeline()
    segment = line.segments[1]  # the first k: its caption read over the still tag, then the tag moving
    moving = [f for f in range(segment.start, segment.still + 1) if np.any(line.w[f] != line.w[f - 1])]
    seconds = moving[len(moving) // 2] / lesson.fps
    wide.evaluate(f"window.qd.lesson.seek({seconds})")
    click(wide, '[data-move="i"]')
    shown = wide.evaluate("window.qd.lesson.idle()")
    q, w = core_after(lesson.at(seconds)["w"], "i")
    np.testing.assert_allclose(shown["q"], q, atol=1e-6)
    np.testing.assert_allclose(shown["w"], w, atol=1e-6)
    # Frame for frame the core's timeline of i from the state shown, each caption read (the move's
    # "× i" over the still tag first) but the first state's, on screen while the lesson was paused.
    data = dict(lesson.state["live"]["pace"], narration=(), lead_in_seconds=0)
    pace = pacing.Pace(**dict(data, tag_points=tuple(map(tuple, data["tag_points"]))))
    keyed = pacing.schedule(program.parse("i"), pace, Demonstrator.from_geodesic(lesson.at(seconds)["w"]))
    keyed = captions.readable(keyed, lambda line: [cue for cue in captions.cues(line) if cue.start > 0])
    frames = wide.evaluate("window.qd.live.frames()")
    assert len(frames["w"]) == keyed.frames
    np.testing.assert_allclose(frames["w"], keyed.w, atol=1e-6)
    still = next(f for f in range(1, keyed.frames) if np.any(keyed.w[f] != keyed.w[0]))
    assert still / lesson.fps < 1.0  # the tag moves soon after the key


@pytest.fixture(scope="module")
def in_degrees(tmp_path_factory):
    return Page(build(tmp_path_factory.mktemp("degrees"), "degrees", "--program", "k j", "--readout-angles", "degrees"))


def test_a_paused_page_shows_the_movies_readout_and_taken_over_writes_it_the_same_way(wide, lesson, in_degrees):
    """The readout in radians by default and in degrees with --readout-angles degrees: paused at
    q = k, the typeset glyphs are typeset.readout's of the state shown in that form and the words
    the movie's (the text baked beside each frame); taken over by the key i, the page's own
    glyphs and words are typeset's of the state it computes, in the same form."""
    expected_at_k = {
        "radians": "= e^((\u03c0/2)k)",
        "degrees": "= e^((180.0\u00b0/2)(+0.000i + 0.000j + 1.000k))",
    }
    for page, angles in ((lesson, "radians"), (in_degrees, "degrees")):
        assert page.state["readout_angles"] == angles
        wide.events.clear()
        wide.open(page.url)
        at_k = next(cue.start for cue in page.cues if cue.text == "q = k") / 1000 + 0.2
        wide.evaluate("window.qd.lesson.pause()")
        wide.evaluate(f"window.qd.lesson.seek({at_k})")
        settle(wide)
        w = page.at(at_k)["w"]
        assert_shows_readout(shown_readout(wide, "#typeset"), w, angles)
        text = typeset.text_of(typeset.readout(w, angles=angles))
        assert wide.evaluate("window.qd.readout()") == text == page.at(at_k)["readout"]
        assert text.split("\n")[1] == expected_at_k[angles]
        key(wide, "i")
        shown = wide.evaluate("window.qd.lesson.idle()")
        assert shown["live"]
        settle(wide)
        assert_shows_readout(shown_readout(wide, "#typeset"), shown["w"], angles)
        assert wide.evaluate("window.qd.readout()") == typeset.text_of(typeset.readout(shown["w"], angles=angles))
        assert wide.console_errors() == []


def test_what_the_viewer_keys_is_drawn_as_blender_draws_it(lesson, tmp_path):
    """Taken over at the lesson's first -1 and moved by j, the page (mask view) shows what
    Blender renders at the end of the program that makes the same moves."""
    small = Browser(*SIZE)
    try:
        small.open(lesson.url + "#mask")
        first_k_k = lesson_timeline().segments[2]
        small.evaluate(f"window.qd.lesson.seek({(first_k_k.still + 5) / lesson.fps})")
        small.evaluate("window.qd.live.run('j')")
        settle(small)
        shown = read_png(small.screenshot(str(tmp_path / "live-mask.png")))[..., 0] > 0.5
    finally:
        small.close()
    reference = Scene("k k j")
    expected = reference.blender_mask(reference.scene.frame_end, tmp_path)
    assert 0.005 < expected.mean() < 0.5
    assert iou(shown, expected) >= 0.9
    assert iou(shown, Scene("k k").blender_mask(1, tmp_path)) < 0.9  # the comparison tells states apart


# --- step by step -------------------------------------------------------------------------------


def test_the_arrows_and_page_keys_step_through_the_held_states_with_their_captions(wide, lesson):
    wide.open(lesson.url)
    holds = holds_in_seconds(lesson_timeline())
    for forward, back in (("ArrowRight", "ArrowLeft"), ("PageDown", "PageUp")):
        wide.evaluate("window.qd.lesson.seek(0)")
        visited = []
        for _ in holds[1:]:
            key(wide, forward)
            shown = state(wide)
            visited.append(shown["time"])
            assert wide.evaluate("window.qd.caption()") == lesson.cue(shown["time"])
            np.testing.assert_allclose(shown["q"], lesson.at(shown["time"])["q"])
        np.testing.assert_allclose(visited, [h[0] for h in holds[1:]], atol=1e-9)
        key(wide, back)
        assert state(wide)["time"] == pytest.approx(holds[-2][0])
    click(wide, "#previous")
    assert state(wide)["time"] == pytest.approx(holds[-3][0])
    click(wide, "#next")
    assert state(wide)["time"] == pytest.approx(holds[-2][0])
    assert "k k = -1: a full twist" in [lesson.cue(h[0]) for h in holds]  # a teacher's caption of a state


# --- accessible ---------------------------------------------------------------------------------

CONTROLS = "button:not([hidden]):not([disabled]), input, select, summary, canvas"  # resume: enabled when taken over


def test_every_control_is_named_large_enough_and_reached_by_tab_with_a_visible_focus(wide, narrated, tmp_path):
    page, _ = narrated
    wide.open(page.url)
    tree = wide.call("Accessibility.getFullAXTree")["nodes"]
    roles = {"button", "slider", "combobox", "spinbutton", "textbox", "checkbox", "DisclosureTriangle"}
    controls = [n for n in tree if not n.get("ignored") and n.get("role", {}).get("value") in roles]
    assert len(controls) >= 20
    assert [n for n in controls if not n.get("name", {}).get("value", "").strip()] == []
    boxes = wide.evaluate(
        f"Array.from(document.querySelectorAll({CONTROLS!r})).filter(e => e.offsetParent !== null || e.tagName === 'CANVAS')"
        ".map(e => { const r = e.getBoundingClientRect(); return [e.id || e.textContent.trim() || e.tagName, r.width, r.height]; })"
    )
    assert [b for b in boxes if b[1] < 24 or b[2] < 24] == []
    wide.evaluate("document.activeElement.blur()")
    unfocused = read_png(wide.screenshot(str(tmp_path / "unfocused.png")))
    reached = []
    for _ in range(3 * len(boxes)):  # round the tab order once
        key(wide, "Tab")
        focus = wide.evaluate(
            "(() => { const e = document.activeElement, s = getComputedStyle(e); return [e === document.body || "
            "e === document.documentElement ? 'BODY' : e.id || e.textContent.trim() || e.tagName, "
            "e.matches(':focus-visible'), s.outlineStyle, parseFloat(s.outlineWidth)]; })()"
        )
        if focus[0] == "BODY" or focus[0] in reached:
            break
        reached.append(focus[0])
        assert focus[1] and focus[2] == "solid" and focus[3] >= 2, focus  # a visible focus
    assert sorted(b[0] for b in boxes) == sorted(reached)  # every control in the tab order, once
    wide.evaluate("document.getElementById('play').focus({focusVisible: true})")
    key(wide, "Tab")
    key(wide, "Tab", shift=True)  # back to the play button, by the keyboard: its focus drawn
    focused = read_png(wide.screenshot(str(tmp_path / "focused.png")))
    assert np.mean(np.any(np.abs(focused - unfocused) > 0.1, axis=2)) > 0.0005  # the focus ring is drawn


def test_space_pauses_c_hides_the_captions_which_are_on_by_default(wide, lesson):
    wide.open(lesson.url)
    assert wide.evaluate("document.getElementById('captions').getAttribute('aria-pressed')") == "true"
    wide.evaluate("window.qd.lesson.seek(0.3)")
    assert wide.evaluate("getComputedStyle(document.getElementById('caption')).display") != "none"
    key(wide, "c")
    assert wide.evaluate("getComputedStyle(document.getElementById('texts')).display") == "none"
    key(wide, "c")
    assert wide.evaluate("getComputedStyle(document.getElementById('texts')).display") != "none"
    key(wide, " ")
    assert wide.evaluate("document.getElementById('play').getAttribute('aria-label')") == "pause"
    played_past(wide, 0.3)
    key(wide, " ")
    assert wide.evaluate("document.getElementById('play').getAttribute('aria-label')") == "play"
    paused = state(wide)["time"]
    wide.evaluate("new Promise(done => setTimeout(done, 300))")
    assert state(wide)["time"] == paused > 0.3
    key(wide, ".")
    assert state(wide)["frame"] == math.floor(paused * lesson.fps + 1e-6) + lesson.first + 1
    key(wide, "End")
    assert state(wide)["frame"] == lesson.state["frame_end"]
    key(wide, "Home")
    assert state(wide)["time"] == 0


def view_of(browser):
    return browser.evaluate("window.qd.view()")


def test_the_view_turns_and_zooms_from_the_keyboard_and_v_brings_back_the_first(wide, lesson):
    wide.open(lesson.url)
    first = view_of(wide)
    key(wide, "ArrowRight", shift=True)
    turned = view_of(wide)
    assert np.linalg.norm(np.subtract(turned["position"], first["position"])) > 0.05
    assert turned["target"] == pytest.approx(first["target"])
    key(wide, "+")
    zoomed = view_of(wide)
    assert np.linalg.norm(np.subtract(zoomed["position"], zoomed["target"])) < 0.9 * np.linalg.norm(
        np.subtract(turned["position"], turned["target"])
    )
    key(wide, "v")
    assert view_of(wide)["position"] == pytest.approx(first["position"])
    assert state(wide)["time"] == 0 and not state(wide)["live"]  # the view keys move nothing else


def test_reduced_motion_keeps_the_camera_still_where_the_movie_swings_it(tmp_path):
    page = Page(build(tmp_path, "orbit", "--program", "i j", "--camera", "orbit"))
    path = page.state["camera_path"]
    swinging = [n for n in range(1, len(path)) if np.linalg.norm(np.subtract(path[n][:3], path[0][:3])) > 0.05]
    assert swinging
    browser = Browser(*SIZE)
    try:
        browser.open(page.url)
        browser.evaluate(f"window.qd.lesson.seek({swinging[-1] / page.fps})")
        settle(browser)
        np.testing.assert_allclose(view_of(browser)["position"], path[swinging[-1]][:3], atol=1e-6)
        browser.call("Emulation.setEmulatedMedia", features=[{"name": "prefers-reduced-motion", "value": "reduce"}])
        browser.open(page.url)
        still = view_of(browser)["position"]
        for n in swinging[:: max(1, len(swinging) // 5)]:
            browser.evaluate(f"window.qd.lesson.seek({n / page.fps})")
            settle(browser)
            assert view_of(browser)["position"] == pytest.approx(still)
    finally:
        browser.close()


# --- layout -------------------------------------------------------------------------------------

BOXES = """(() => {
  const box = (e) => { const r = e.getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; };
  const shown = (e) => e && getComputedStyle(e).display !== 'none' && e.getBoundingClientRect().width > 0;
  const found = {};
  for (const id of ['caption', 'subtitle', 'typeset', 'inset-frame', 'controls', 'panel']) {
    const e = document.getElementById(id);
    if (shown(e)) found[id] = box(e);
  }
  document.querySelectorAll('#controls > *, #panel button, #panel select, #panel input').forEach((e, n) => {
    if (shown(e)) found[`control ${n} ${e.id || e.textContent.trim()}`] = box(e);
  });
  return found;
})()"""


def overlapping(boxes, apart):
    """Pairs of boxes (left, top, right, bottom) that share area, among the pairs ``apart`` names."""

    def meet(a, b):
        return min(a[2], b[2]) - max(a[0], b[0]) > 0.5 and min(a[3], b[3]) - max(a[1], b[1]) > 0.5

    return [(a, b) for a, b in apart if a in boxes and b in boxes and meet(boxes[a], boxes[b])]


def apart_pairs(boxes):
    """What must not overlap: the captions, the readout, the inset and every control, each from each."""
    texts = ["caption", "subtitle", "typeset", "inset-frame"]
    controls = [name for name in boxes if name.startswith("control ")]
    pairs = [(a, b) for n, a in enumerate(texts) for b in texts[n + 1 :]]
    pairs += [(a, b) for a in texts for b in controls + ["controls", "panel"]]
    pairs += [(a, b) for n, a in enumerate(controls) for b in controls[n + 1 :]]
    return pairs


def glyph_sizes(browser, svg):
    """The rendered font size in CSS pixels of each glyph of ``svg`` (#typeset, #caption), with its scale."""
    return browser.evaluate(
        f"Array.from(document.querySelectorAll('#{svg} text')).filter(t => t.textContent.trim())"
        ".map(t => [t.getScreenCTM().a * parseFloat(t.getAttribute('font-size')), parseFloat(t.getAttribute('font-size'))])"
    )


@pytest.mark.parametrize("size", [(1280, 720), (600, 900), (1024, 768), (1920, 1080)])
def test_nothing_overlaps_and_the_texts_are_large(narrated, size, tmp_path):
    """At each size the captions, the narration, the readout, the inset and every control keep
    apart (their boxes measured), within the window; the readout's and the captions' text at least
    24 px (the readout's exponent 0.7 of that)."""
    page, _ = narrated
    browser = Browser(*size)
    try:
        browser.open(page.url)
        spoken = captions.parse_subtitles(web_twin.read_narration(page.path.read_text(encoding="utf-8"))[0])
        cue = max(spoken, key=lambda c: len(c.text))
        browser.evaluate(
            f"window.qd.lesson.seek({(cue.start + cue.end) / 2000})"
        )  # a caption and the narration at once
        settle(browser)
        browser.screenshot(str(tmp_path / f"layout-{size[0]}x{size[1]}.png"))
        boxes = browser.evaluate(BOXES)
        assert {"caption", "subtitle", "typeset", "inset-frame", "controls", "panel"} <= set(boxes)
        assert overlapping(boxes, apart_pairs(boxes)) == []
        width, height = size
        outside = {
            n: b for n, b in boxes.items() if b[0] < -0.5 or b[1] < -0.5 or b[2] > width + 0.5 or b[3] > height + 0.5
        }
        assert outside == {}
        readout, caption = glyph_sizes(browser, "typeset"), glyph_sizes(browser, "caption")
        assert min(px for px, scale in readout if scale == 1) >= 24 - 0.01  # CSS lays boxes out in 1/64 px
        assert min(px for px, _ in readout) >= 0.7 * 24 - 0.01
        assert min(px for px, scale in caption if scale == 1) >= 24 - 0.01
        assert (
            float(browser.evaluate("parseFloat(getComputedStyle(document.getElementById('subtitle')).fontSize)")) >= 24
        )
        assert browser.console_errors() == []
    finally:
        browser.close()


def test_the_captions_are_typeset_as_in_the_movie(wide, lesson):
    """At 1280x720 each caption's glyphs are typeset.layout's of the lines the movie wraps it to
    (typeset.wrap at the frame's caption width): bold i, j, k, raised squares, true minus signs."""
    wide.open(lesson.url)
    width = typeset.caption_width(RESOLUTION)
    texts = {cue.text: cue for cue in lesson.cues}
    assert len(texts) >= 8 and any("²" in text for text in texts)
    for text, cue in texts.items():
        wide.evaluate(f"window.qd.lesson.seek({(cue.start + 1) / 1000})")
        found = wide.evaluate(
            "Array.from(document.querySelectorAll('#caption text')).map(t => [t.textContent, t.getAttribute('font-weight'), "
            "+t.getAttribute('x'), -t.getAttribute('y'), +t.getAttribute('font-size')])"
        )
        expected = typeset.layout("\n".join(typeset.wrap(text, width)), "center")
        assert [(g[0], g[1] == "bold") for g in found] == [(g.character, g.style == "bold") for g in expected], text
        np.testing.assert_allclose([g[2:] for g in found], [(g.x, g.y, g.scale) for g in expected], atol=1e-9)
        assert wide.evaluate("window.qd.caption()") == text


def test_the_tours_page_is_at_most_8_mb_with_its_sound_too(tour, tmp_path):
    import wave

    size = tour.path.stat().st_size
    seconds = (tour.state["frame_end"] - tour.state["frame_start"] + 1) / tour.fps
    noise = np.random.default_rng(37).integers(-8000, 8000, int(seconds * 22050), dtype=np.int16)
    with wave.open(str(tmp_path / "tour.wav"), "wb") as written:
        written.setnchannels(1)
        written.setsampwidth(2)
        written.setframerate(22050)
        written.writeframes(noise.tobytes())
    voiced = build(tmp_path, "voiced", "--audio", tmp_path / "tour.wav")
    print(f"the tour's page: {size / 1e6:.2f} MB; with {seconds:.1f} s of sound: {voiced.stat().st_size / 1e6:.2f} MB")
    assert size <= MAX_PAGE_BYTES and voiced.stat().st_size <= MAX_PAGE_BYTES


def test_screenshots_of_the_tour_at_1280x720_and_600x900(tour, tmp_path):
    """The screenshots a teacher would look at, kept for looking at (QD_ARTIFACTS or the folder
    printed): the tour mid-lesson, taken over, and narrow; measured above, judged by eye."""
    import os

    folder = Path(os.environ.get("QD_ARTIFACTS", tmp_path))
    folder.mkdir(parents=True, exist_ok=True)
    for size, name in (((1280, 720), "wide"), ((600, 900), "narrow")):
        browser = Browser(*size)
        try:
            browser.open(tour.url)
            held_at_i = next(cue.start for cue in tour.cues if cue.text == "q = i") / 1000
            browser.evaluate(f"window.qd.lesson.seek({held_at_i + 0.5})")
            settle(browser)
            browser.screenshot(str(folder / f"lesson-{name}.png"))
            browser.evaluate("window.qd.live.run('j -k')")
            settle(browser)
            browser.screenshot(str(folder / f"lesson-{name}-live.png"))
            assert browser.console_errors() == []
        finally:
            browser.close()
    print(f"screenshots in {folder}")


def test_the_gallerys_web_screenshots_are_current(tmp_path):
    """docs/gallery's web-twin.png, web-narrow.png and live.png are what `render_gallery.py --web`
    makes of today's pages (regenerate them with it when a page changes)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("render_gallery", ROOT / "scripts" / "render_gallery.py")
    gallery = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gallery)
    assert gallery.web_screenshots(tmp_path, 2) == 0
    for name in ("web-twin", "web-narrow", "live"):
        made, kept = (
            read_png(tmp_path / f"{name}.png")[..., :3],
            read_png(ROOT / "docs" / "gallery" / f"{name}.png")[..., :3],
        )
        assert made.shape == kept.shape, name
        differs = np.mean(np.max(np.abs(made - kept), axis=2) > 0.1)
        assert differs < 0.01, (
            f"docs/gallery/{name}.png is out of date ({differs:.1%} of it differs): run render_gallery.py --web"
        )
