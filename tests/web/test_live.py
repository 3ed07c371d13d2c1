"""The live page (render_movie.py --live) in headless Chromium: its mathematics is the core's
(fixtures written by the Python core at test time, so a change on either side shows), keys and
buttons move the demonstrator as the core says, and what it draws is what Blender renders."""

import dataclasses
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from qd_addon.core import belt as core_belt
from qd_addon.core.demonstrator import Demonstrator, State
from qd_addon.exports import live_page, web_twin
from qd_addon.pipeline import scene
from qd_addon.presentation import captions, pacing, program, typeset
from tests.pipeline.conftest import read_png
from tests.web.conftest import (
    RESOLUTION,
    SIZE,
    Scene,
    Twin,
    assert_shows_readout,
    inset_backdrop,
    iou,
    settle,
    shown_readout,
)

ROOT = Path(__file__).resolve().parents[2]
SCENE_PROGRAM = "i j -k i"
#: Programs for the fixtures: every kind of move, belt tricks automatic and explicit, a hold past
#: -1 at a half turn (where the frame count rounds a half), captions given and added.
PROGRAMS = (
    "i j k",
    "k k trick k k",
    "hold:k:720 reset",
    "-k hold:i:450 pause:0.5 reset",
    'i i j pause -j "the end" i +"more" k',
    'k ="i j k = -1" +"more" reset pause ="still" "a flip" i ="the tag reads i"',
    "j -i hold:-j:630 k reset -k",
)


class Live(Twin):
    """The live page of a scene built from SCENE_PROGRAM, and the scene (for Blender's renders)."""

    def __init__(self, folder, *arguments):
        self.program = SCENE_PROGRAM
        self.scene, self.preset, self.animated = scene.build_scene(
            scene.SceneOptions(program=SCENE_PROGRAM, resolution=RESOLUTION)
        )
        self.path = Path(folder) / "live.html"
        result = subprocess.run(
            [sys.executable, str(ROOT / "scripts" / "render_movie.py"), "--live", "--program", SCENE_PROGRAM]
            + [*arguments, "--out", str(self.path)],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert result.returncode == 0, result.stdout + result.stderr
        self.url = self.path.as_uri()


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    return Live(tmp_path_factory.mktemp("live"))


def page_timeline(browser, text, pace, readable=False):
    """The page's timeline of ``text`` (``readable``: its captions held long enough to read)."""
    built = f"window.qd.live.core.timeline({json.dumps(text)}, {json.dumps(pace)})"
    built = f"window.qd.live.core.readable({built})" if readable else built
    return browser.evaluate(
        f"(() => {{ const c = window.qd.live.core, b = {built}; "
        "return { w: b.w, q: b.q, cues: c.cues(b), segments: b.segments.map((s) => [s.start, s.still, s.end, s.tricks]) }; })()"
    )


def pace_data(pace):
    return dataclasses.asdict(pace)


def test_the_page_is_one_small_file_that_loads_nothing(live):
    html = live.path.read_text(encoding="utf-8")
    assert live.path.stat().st_size <= 2_000_000
    assert not re.search(r"""(src|href)\s*=\s*["'](https?:)?//""", html)
    assert not re.search(r"""(from|import)\s*\(?\s*["']https?:""", html)
    assert "fetch(" not in html.replace("prefetch(", "")
    assert live_page.read_data(html)["program"] == SCENE_PROGRAM
    assert not list(live.path.parent.glob(".*"))  # no temporaries left


def test_programs_give_the_cores_states_and_captions_frame_for_frame(browser, live):
    """The page's port of program, demonstrator and pacing against pacing.schedule: states to
    1e-6 each frame, the same frame count, segments and caption cues; and with every caption held
    long enough to read (the page's readable against captions.readable), as the page keys them."""
    browser.events.clear()
    browser.open(live.url)
    pace = pacing.Pace()
    for text in PROGRAMS:
        paced = pacing.schedule(program.parse(text), pace)
        for expected, readable in ((paced, False), (captions.readable(paced), True)):
            found = page_timeline(browser, text, pace_data(pace), readable)
            what = f"{text} (readable: {readable})"
            assert len(found["w"]) == expected.frames, what
            np.testing.assert_allclose(found["w"], expected.w, atol=1e-6, rtol=0, err_msg=what)
            np.testing.assert_allclose(found["q"], expected.q, atol=1e-6, rtol=0, err_msg=what)
            assert found["segments"] == [
                [s.start, s.still, s.end, [list(t) for t in s.tricks]] for s in expected.segments
            ], what
            assert [(c["start"], c["end"], c["text"]) for c in found["cues"]] == [
                (c.start, c.end, c.text) for c in captions.cues(expected)
            ], what
        assert expected.frames > paced.frames, text  # some caption was too short to read
    assert browser.console_errors() == []


def test_a_slower_pace_and_the_explicit_belt_trick_agree_too(browser, live):
    browser.open(live.url)
    pace = pacing.Pace(multiply_seconds=2.1, hold_seconds=0.3, trick_seconds=3.5, pause_seconds=0.4, reset_seconds=1.5)
    text = "i i pause -k k hold:j:540 reset"
    expected = pacing.schedule(program.parse(text), pace, Demonstrator(belt_trick="explicit", s_max=0.15))
    found = browser.evaluate(
        f"(() => {{ const b = window.qd.live.core.timeline({json.dumps(text)}, {json.dumps(pace_data(pace))}, "
        "{belt_trick: 'explicit', s_max: 0.15}); return { w: b.w, q: b.q }; })()"
    )
    assert len(found["w"]) == expected.frames
    np.testing.assert_allclose(found["w"], expected.w, atol=1e-6, rtol=0)
    np.testing.assert_allclose(found["q"], expected.q, atol=1e-6, rtol=0)


def test_a_product_a_rounding_from_minus_one_lands_on_it_as_in_the_core(browser, live):
    """From states rounded to single precision (as the lesson page's keys hold them: i j is k with
    w = (pi/2 + 4e-8) k), the page's multiplication by k lands on -1 with the full twist about k in
    the steps the core takes (Demonstrator.multiply's snap), no belt trick; fromState keeps a
    state exactly and refuses what from_state refuses."""
    browser.open(live.url)
    for text in ("i j", "j -i", "-i -j", "i i j j k"):
        exact = Demonstrator()
        program.run_program(exact, text)
        rounded = exact.w.astype(np.float32).astype(float)
        core_states = Demonstrator.from_geodesic(rounded).multiply("k")
        found = browser.evaluate(
            f"window.qd.live.core.Demonstrator.fromGeodesic({json.dumps(rounded.tolist())}).multiply('k')"
        )
        assert len(found) == len(core_states) == math.ceil((math.pi / 2) / 0.02), text
        np.testing.assert_allclose([s["w"] for s in found], [s.w for s in core_states], atol=1e-9, err_msg=text)
        assert found[-1]["q"] == [-1, 0, 0, 0]
        np.testing.assert_allclose(found[-1]["w"], [0, 0, math.pi], atol=1e-6)
    exact = Demonstrator()
    program.run_program(exact, "i j")
    state = {"q": exact.q.tolist(), "w": exact.w.tolist()}
    kept = browser.evaluate(f"window.qd.live.core.Demonstrator.fromState({json.dumps(state)}, 0.05).state")
    assert kept == state
    for bad, message in ((([1, 0, 0, 0], [0, 0, 1]), "is not e^w"), (([-1, 0, 0, 0], [0, 0, 3.2]), "|w| <= pi")):
        with pytest.raises(RuntimeError, match=re.escape(message)):
            browser.evaluate(f"window.qd.live.core.Demonstrator.fromState({json.dumps({'q': bad[0], 'w': bad[1]})})")
        with pytest.raises(ValueError, match=re.escape(message)):
            Demonstrator.from_state(State(np.array(bad[0], dtype=float), np.array(bad[1], dtype=float)))


def test_the_belts_vertices_are_the_cores(browser, live):
    """w to ribbon vertices (section 4.2, eq. 13-14) against core.belt.ribbon_vertices, to 1e-5,
    for the straight belt, tiny twists, everyday states and the full twist |w| = pi."""
    browser.open(live.url)
    shape = live_page.read_data(live.path.read_text(encoding="utf-8"))["belt"]
    rng = np.random.default_rng(25)
    directions = rng.normal(size=(6, 3))
    directions /= np.linalg.norm(directions, axis=1)[:, None]
    states = [np.zeros(3), np.array([0, 0, 1e-13]), np.array([3e-5, 0, 0]), np.array([0, 0, math.pi])]
    states += [d * r for d, r in zip(directions, (0.3, 1.0, math.pi / 2, 2.5, 3.1, math.pi))]
    for w in states:
        expected = core_belt.ribbon_vertices(
            w, shape["samples"], shape["half_width"], shape["thickness"], shape["length"]
        )
        found = browser.evaluate(
            f"Array.from(window.qd.live.core.ribbon({json.dumps(w.tolist())}, {json.dumps(shape)}))"
        )
        np.testing.assert_allclose(np.reshape(found, (-1, 3)), expected, atol=1e-5, rtol=0, err_msg=str(w))


def readout_states():
    """States for the readout: 1 and -1 (about each axis), +-i, +-j, +-k, every multiple m pi/d
    (d <= 6) of the half angle about each axis and about others, random w, w near pi and near 0,
    and rounding edges (exact binary ties such as 1.0625, which Python rounds to even)."""
    rng = np.random.default_rng(34)
    directions = rng.normal(size=(40, 3))
    directions /= np.linalg.norm(directions, axis=1)[:, None]
    states = [[0.0, 0.0, 0.0], [math.pi, 0, 0], [0, -math.pi, 0], [0, 0, math.pi], [0, 0, -1e-9], [0, 0, 1e-4]]
    states += [list(sign * math.pi / 2 * axis) for axis in np.eye(3) for sign in (1, -1)]
    halves = [m * math.pi / d for d in range(1, 7) for m in range(1, d + 1) if math.gcd(m, d) == 1]
    states += [list(half * axis) for half in halves for axis in (*np.eye(3), -np.eye(3)[2], directions[0])]
    states += [list(d * r) for d, r in zip(directions, rng.uniform(0, math.pi, len(directions)))]
    states += [list(d * (math.pi - 10.0**e)) for d, e in zip(directions[:12], np.linspace(-12, -2, 12))]
    states += [list(d * 10.0**e) for d, e in zip(directions[12:20], np.linspace(-9, -2, 8))]
    states += [[-1.2, 0.00004, 2.0], [0, 0, 1.0625], [0, 0.0625, 0], [0, 0, 1.5705], [0, 0, 1.5715], [0.3, 0.4, 0]]
    return states


def test_the_readout_is_typesets_in_radians_and_in_degrees(browser, live):
    """readoutGlyphs(w, layout, angles) is typeset.readout(w, angles=...): the same characters and
    styles at the same places and scales, as many glyphs for every state in both forms, and the
    same text (typeset.text_of); the forms a class writes, spelled out; a bad form or state refused."""
    browser.open(live.url)
    layout = json.dumps(web_twin.readout_layout())
    states = readout_states()
    for angles in ("radians", "degrees"):
        found = browser.evaluate(
            f"(() => {{ const c = window.qd.live.core, layout = {layout}; return {json.dumps(states)}.map((w) => {{ "
            f"const glyphs = c.readoutGlyphs(w, layout, {json.dumps(angles)}); "
            "return {glyphs, text: c.textOf(glyphs, layout)}; }); })()"
        )
        for w, page in zip(states, found):
            expected = typeset.readout(w, angles=angles)
            assert [(g["character"], g["style"]) for g in page["glyphs"]] == [
                (g.character, g.style) for g in expected
            ], (
                angles,
                w,
            )
            np.testing.assert_allclose(
                [[g["x"], g["y"], g["scale"]] for g in page["glyphs"]],
                [[g.x, g.y, g.scale] for g in expected],
                atol=1e-12,
                err_msg=f"{angles} {w}",
            )
            assert page["text"] == typeset.text_of(expected), (angles, w)
        assert len({len(page["glyphs"]) for page in found}) == 1
    spelled = {
        ("radians", (0, 0, math.pi / 2)): "= e^((\u03c0/2)k)",
        ("radians", (0, -math.pi / 2, 0)): "= e^(\u2212(\u03c0/2)j)",
        ("radians", (0, 0, 0)): "= e^(0u), any axis u",
        ("radians", (0, 0, math.pi)): "= e^(\u03c0u), any axis u",
        ("radians", (0, 0, 1.0625)): "= e^(1.062k)",
        ("radians", (0, 0.6 * math.pi / 3, 0.8 * math.pi / 3)): "= e^((\u03c0/3)(+0.000i + 0.600j + 0.800k))",
        ("degrees", (0, 0, math.pi / 2)): "= e^((180.0\u00b0/2)(+0.000i + 0.000j + 1.000k))",
        ("degrees", (0, 0, 0)): "= e^((0.000\u00b0/2)(any axis))",
        ("degrees", (math.pi, 0, 0)): "= e^((360.0\u00b0/2)(any axis))",
    }
    for (angles, w), line in spelled.items():
        text = browser.evaluate(
            f"window.qd.live.core.textOf(window.qd.live.core.readoutGlyphs({json.dumps(w)}, {layout}, "
            f"{json.dumps(angles)}), {layout})"
        )
        assert text.split("\n")[1] == line, (angles, w)
    with pytest.raises(RuntimeError, match=re.escape("angles must be one of radians, degrees, got 'gradians'")):
        browser.evaluate(f"window.qd.live.core.readoutGlyphs([0, 0, 1], {layout}, 'gradians')")
    with pytest.raises(RuntimeError, match=re.escape("a readout needs a finite geodesic with |w| <= pi")):
        browser.evaluate(f"window.qd.live.core.readoutGlyphs([0, 0, 4], {layout})")


@pytest.fixture(scope="module")
def live_in_degrees(tmp_path_factory):
    return Live(tmp_path_factory.mktemp("degrees"), "--readout-angles", "degrees")


def test_the_live_page_writes_the_readout_as_its_run_asks(browser, live, live_in_degrees):
    """render_movie.py --live writes the readout's exponent in radians unless --readout-angles
    degrees: at 1 and after k, the page's glyphs are typeset.readout's in that form, and its
    words (the readout's label) typeset.text_of's."""
    for page, angles, at_k in (
        (live, "radians", "= e^((\u03c0/2)k)"),
        (live_in_degrees, "degrees", "= e^((180.0\u00b0/2)(+0.000i + 0.000j + 1.000k))"),
    ):
        assert live_page.read_data(page.path.read_text(encoding="utf-8"))["readout_angles"] == angles
        browser.open(page.url)
        for moves in ("", "k"):
            if moves:
                browser.evaluate(f"window.qd.live.run({moves!r})")
            w = browser.evaluate("window.qd.live.idle().then(() => window.qd.live.state())")["w"]
            settle(browser)
            assert_shows_readout(shown_readout(browser, "#readout"), w, angles)
            label = browser.evaluate("document.getElementById('readout').getAttribute('aria-label')")
            assert label == typeset.text_of(typeset.readout(w, angles=angles)).replace("\n", ", ")
        assert label.endswith(", " + at_k)
        assert browser.console_errors() == []


def press(browser, key, shift=False):
    code = f"Key{key.upper()}"
    for kind in ("keyDown", "keyUp"):
        browser.call(
            "Input.dispatchKeyEvent",
            type=kind,
            key=key.upper() if shift else key,
            code=code,
            text=(key.upper() if shift else key) if kind == "keyDown" else "",
            modifiers=8 if shift else 0,
            windowsVirtualKeyCode=ord(key.upper()),
        )


def test_the_page_takes_and_refuses_the_programs_of_the_shared_corpus_as_the_command_line_does(browser, live):
    """One grammar (issue 35.6): every program of tests/presentation/program_corpus.json gives, in
    the page's JavaScript, the moves or the exact message the Python language gives (that test:
    tests/presentation/test_program.py); the page's caption characters are the language's."""
    browser.open(live.url)
    corpus = json.loads((ROOT / "tests" / "presentation" / "program_corpus.json").read_text(encoding="utf-8"))
    found = browser.evaluate(
        f"(() => {{ const c = window.qd.live.core, layout = {json.dumps(web_twin.readout_layout())}; "
        f"return {json.dumps(corpus['programs'])}.map((e) => {{ "
        "const text = e.program.repeat(e.repeat || 1) + (e.then || ''); "
        f"try {{ const moves = c.acceptProgram(text, {json.dumps(corpus['resolution'])}, layout); c.timeline(text); "
        "return {moves: moves.map((m) => [m.token, m.caption, m.added, m.reached])}; } "
        "catch (error) { return {error: error.message}; } }); })()"
    )
    expected = [{"error": e["error"]} if "error" in e else {"moves": e["moves"]} for e in corpus["programs"]]
    assert [f == e for f, e in zip(found, expected)] == [True] * len(expected), [
        (e["program"][:40], f) for e, f, x in zip(corpus["programs"], found, expected) if f != x
    ]
    characters = browser.evaluate("[...window.qd.live.core.CAPTION_CHARACTERS]")
    assert sorted(characters) == sorted(program.CAPTION_CHARACTERS)
    assert browser.evaluate("window.qd.live.core.WHITE_SPACE") == program.WHITE_SPACE
    with pytest.raises(RuntimeError, match=re.escape("program token 1 'pause:1_0': the pause '1_0' is not a number")):
        browser.evaluate("window.qd.live.run('pause:1_0')")  # refused by the page's own field too
    assert browser.evaluate("document.getElementById('status').textContent").startswith("program token 1 'pause:1_0'")


def test_key_presses_move_the_demonstrator_as_the_core_says(browser, live):
    """i, j, shift+K (−k), k, k, t (the belt trick at −1) and r (reset), pressed through the DevTools
    protocol: after each has played, the state is the core's."""
    browser.events.clear()
    browser.open(live.url)
    done, core_program = [], []
    for key, shift, token in (
        ("i", False, "i"),
        ("j", False, "j"),
        ("k", True, "-k"),
        ("k", False, "k"),
        ("k", False, "k"),
    ):
        press(browser, key, shift)
        core_program.append(token)
        done.append(browser.evaluate("window.qd.live.idle().then(() => window.qd.live.state())"))
        demonstrator = Demonstrator()
        final = program.run_program(demonstrator, " ".join(core_program))[-1]
        np.testing.assert_allclose(done[-1]["q"], final.q, atol=1e-6)
        np.testing.assert_allclose(done[-1]["w"], final.w, atol=1e-6)
    assert captions.state_name(done[-1]["q"]) == captions.MINUS + "1"
    press(browser, "t")
    tricked = browser.evaluate("window.qd.live.idle().then(() => window.qd.live.state())")
    np.testing.assert_allclose(tricked["w"], -np.array(done[-1]["w"]), atol=1e-6)  # the geodesic reversed, q still -1
    press(browser, "r")
    home = browser.evaluate("window.qd.live.idle().then(() => window.qd.live.state())")
    assert home["q"] == [1, 0, 0, 0] and home["w"] == [0, 0, 0]
    assert home["frame"] > tricked["frame"] > done[0]["frame"] > 0
    assert browser.console_errors() == []


def test_run_keys_a_program_at_the_pages_pace_and_resolves_when_played(browser, live):
    """The program keyed at the page's pace (as many frames as the pipeline's pacing gives it),
    played through frame by frame rather than jumped to its end, and the promise resolved once
    its last frame is shown: the frames shown, sampled at every animation frame while it runs."""
    browser.open(live.url)
    shown, seen = browser.evaluate(
        "(() => { const shown = window.qd.live.state().frame, seen = []; let running = true; "
        "const sample = () => { seen.push(window.qd.live.state().frame); if (running) requestAnimationFrame(sample); }; "
        "requestAnimationFrame(sample); "
        "return window.qd.live.run('i j').then(() => { running = false; return [shown, seen]; }); })()"
    )
    expected = captions.readable(
        pacing.schedule(program.parse("i j"), live.animated.schedule.pace)
    )  # each caption read
    last = expected.frames - 1
    assert seen == sorted(seen) and shown <= seen[0] and seen[-1] <= last  # forwards, never past the end
    assert len({frame for frame in seen if shown < frame < last}) >= 3  # played through, not jumped
    state = browser.evaluate("window.qd.live.state()")
    assert state["frame"] == last
    np.testing.assert_allclose(state["q"], expected.q[-1], atol=1e-6)
    assert browser.evaluate("window.qd.live.caption()") == "i j = k"


def test_a_bad_program_is_refused_with_a_message_and_changes_nothing(browser, live):
    browser.events.clear()
    browser.open(live.url)
    before = browser.evaluate("window.qd.live.frames().w.length")
    for text in ("i x j", "i trick", 'i "unclosed'):
        with pytest.raises(RuntimeError, match="program token|belt trick needs"):
            browser.evaluate(f"window.qd.live.run({json.dumps(text)})")
        assert "token" in browser.evaluate("document.getElementById('status').textContent") or "trick" in text
        assert browser.evaluate("window.qd.live.frames().w.length") == before
    assert browser.evaluate("window.qd.live.state()")["q"] == [1, 0, 0, 0]


def test_buttons_answer_a_tap_and_are_big_enough_to_touch(browser, live):
    browser.open(live.url)
    heights = browser.evaluate(
        "Array.from(document.querySelectorAll('#keys button')).map(b => b.getBoundingClientRect().height)"
    )
    assert len(heights) == 9 and min(heights) >= 44
    box = browser.evaluate(
        "(() => { const b = document.querySelector('[data-move=\"k\"]'); b.scrollIntoView(); "
        "const r = b.getBoundingClientRect(); "
        "return [r.x + r.width / 2, r.y + r.height / 2]; })()"
    )
    before = browser.evaluate("window.qd.live.frames().w.length")
    browser.call("Emulation.setTouchEmulationEnabled", enabled=True, maxTouchPoints=1)
    try:
        for kind, points in (("touchStart", [{"x": box[0], "y": box[1]}]), ("touchEnd", [])):
            browser.call("Input.dispatchTouchEvent", type=kind, touchPoints=points)
    finally:
        browser.call("Emulation.setTouchEmulationEnabled", enabled=False)
    state = browser.evaluate(
        f"new Promise((done, fail) => {{ let n = 0; const wait = () => window.qd.live.frames().w.length > {before} ? "
        "window.qd.live.idle().then(() => done(window.qd.live.state())) : ++n > 150 ? fail(new Error('no tap')) : "
        "setTimeout(wait, 20); wait(); })"
    )
    np.testing.assert_allclose(state["q"], [0, 0, 0, 1], atol=1e-6)


def test_the_silhouette_matches_blenders_render(browser, live, tmp_path):
    """The page's belt and tag (mask view) against Blender's Workbench render of the same frames of
    the same program: the start, the middle of each move, each state reached. The scene is built
    again here: the scene of a page built since (live_in_degrees's) removed the module's."""
    reference = Scene(SCENE_PROGRAM)
    browser.open(live.url + "#mask")
    browser.evaluate(f"window.qd.live.run({json.dumps(SCENE_PROGRAM)})")
    segments = reference.animated.schedule.segments
    frames = sorted({1, *[(s.start + s.still) // 2 + 1 for s in segments[1:]], *[s.still + 1 for s in segments[1:]]})
    scores, shown = {}, {}
    for frame in frames:
        expected = reference.blender_mask(frame, tmp_path)
        assert 0.005 < expected.mean() < 0.5
        browser.evaluate(f"window.qd.live.seek({frame - reference.scene.frame_start})")
        shown[frame] = read_png(browser.screenshot(str(tmp_path / f"live-{frame}.png")))[..., 0] > 0.5
        scores[frame] = iou(shown[frame], expected)
    assert min(scores.values()) >= 0.9, scores
    assert iou(shown[frames[0]], shown[frames[len(frames) // 2]]) < 0.9  # the comparison tells states apart
    assert SIZE[0] / SIZE[1] == RESOLUTION[0] / RESOLUTION[1]


def test_captions_are_large_the_layout_uses_the_width_and_the_inset_shows_the_tag(live, tmp_path):
    from tests.web.browser import Browser

    wide = Browser(1280, 720)
    try:
        wide.open(live.url)
        wide.evaluate("window.qd.live.run('i')")
        size = wide.evaluate("parseFloat(getComputedStyle(document.getElementById('caption')).fontSize)")
        assert size >= 24
        view = wide.evaluate("document.getElementById('view').getBoundingClientRect().width")
        panel = wide.evaluate("document.getElementById('panel').getBoundingClientRect().width")
        assert view + panel >= 1270 and panel >= 250
        readout = wide.evaluate("document.getElementById('readout').getBoundingClientRect().width")
        assert readout >= 0.8 * panel - 40
        colours = wide.evaluate(
            "Array.from(document.querySelectorAll('#readout text')).filter(t => 'ijk'.includes(t.textContent) "
            "&& t.getAttribute('font-weight') === 'bold').map(t => getComputedStyle(t).fill)"
        )
        assert len(set(colours)) == 3
        backdrop = live_page.read_data(live.path.read_text(encoding="utf-8"))["inset"]["backdrop"]
        assert 0.3 < inset_backdrop(wide, tmp_path, backdrop) < 0.95  # the tag inset, the tag on its backdrop
        assert wide.console_errors() == []
    finally:
        wide.close()


def test_the_program_field_runs_its_program(browser, live):
    browser.open(live.url)
    assert browser.evaluate("document.getElementById('program').value") == SCENE_PROGRAM
    browser.evaluate(
        "(() => { document.getElementById('program').value = 'k k hold:i:360'; "
        "document.querySelector('#program-form button').click(); })()"
    )
    state = browser.evaluate("window.qd.live.idle().then(() => window.qd.live.state())")
    final = program.run_program(Demonstrator(), "k k hold:i:360")[-1]
    np.testing.assert_allclose(state["q"], final.q, atol=1e-6)
    np.testing.assert_allclose(state["w"], final.w, atol=1e-6)
