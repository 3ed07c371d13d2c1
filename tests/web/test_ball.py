"""The rotation ball (--rotation-ball) in the lesson page and the live page, in headless Chromium:
qd_core.js's port of rotation_ball.path against the Python core's, the lesson page's ball at its
frames against the movie's marker (kinds.ball_display), the jumps of k k and k k k k, the ball
taken over and in the live page, and the ball as drawn: where it is, its colours, its text, clear
of the readout, the captions, the inset and the controls."""

import json
import math

import numpy as np
import pytest

from qd_addon.core import quat, rotation_ball
from qd_addon.exports import web_twin
from qd_addon.kinds import ball_display
from qd_addon.pipeline import render
from qd_addon.pipeline.contrast import relative_luminance
from qd_addon.presentation import eyepoint
from tests.core.test_rotation_ball import AXES, SURFACE_ZEROS, random_loop, surface_run, turns
from tests.pipeline.conftest import read_png
from tests.web.browser import Browser
from tests.web.conftest import Twin, settle

PI = math.pi
BACKDROP = (0xD9, 0xD9, 0xD9)  # the view's backdrop (twin.js, live.js), sRGB


@pytest.fixture(scope="module")
def lesson(tmp_path_factory):
    """The ball preset's lesson page (k k, then k k again) and the scene it was made from."""
    return Twin("ball", tmp_path_factory.mktemp("ball"))


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    out = tmp_path_factory.mktemp("live") / "live.html"
    assert render.main(["--live", "--rotation-ball", "--program", "k k", "--out", str(out)]) == 0
    return out


def page_state(twin):
    return web_twin.read_page(twin.path.read_text(encoding="utf-8"))[2]


# --- the port -------------------------------------------------------------------------------------


def surface_cases():
    """The core's tests' paths on and near the surface: touching it and turning back, crossing it at
    an exact zero (of each sign and rounding), running along it, rounding noise and a crossing
    inside the band, starting on it, staying on it."""
    cases = []
    going = turns((0, 0, 1), np.linspace(0, PI, 20)[:-1])
    for zero in SURFACE_ZEROS:
        touch = np.array([[zero, 0.0, 0.0, 1.0]])
        cases.append(np.concatenate([going, touch, going[::-1]]))
        cases.append(np.concatenate([going, touch, turns((0, 0, 1), np.linspace(PI, 2 * PI, 20)[1:])]))
    into = turns((1, 0, 0), np.linspace(0, PI, 15))
    a = np.linspace(0, PI / 2, 15)[1:, None]
    inwards = np.concatenate([np.sin(a), 0 * a, np.cos(a), 0 * a], axis=1)
    along = surface_run(np.linspace(0, PI / 2, 30)[1:])
    cases += [np.concatenate([into, along, inwards]), np.concatenate([into, along, inwards * [-1, 1, 1, 1]])]
    noisy = surface_run(np.linspace(0, PI / 2, 31))
    noisy[:, 0] = 1e-17 * (-1.0) ** np.arange(31)
    cases.append(np.concatenate([into[:-1], quat.normalize(noisy)]))
    for band in (0.5 * rotation_ball.SURFACE, 3 * rotation_ball.SURFACE):
        near = quat.normalize([[band, 0, 0, 1], [-band, 0, 0, 1], [-0.1, 0, 0, 1]])
        cases.append(np.concatenate([turns((0, 0, 1), np.linspace(0, 3.0, 10)), near]))
    b = np.linspace(0, PI / 2, 12)[:, None]
    towards_one = np.concatenate([np.sin(b), 0 * b, 0 * b, np.cos(b)], axis=1)
    cases += [towards_one, towards_one * [-1, 1, 1, 1], np.array([[0.0, 0.0, 1.0, 0.0]] * 3)]
    return cases


def port_cases():
    cases = [
        turns(axis, angles) for axis in AXES for angles in (np.linspace(0, 4 * PI, 90), -np.linspace(0, 3.5 * PI, 73))
    ]
    for seed in range(12):
        rng = np.random.default_rng(seed)
        loop = random_loop(rng, home=-1.0 if seed % 2 else 1.0)
        cases.append(loop * np.where(rng.random(len(loop)) < 0.5, -1.0, 1.0)[:, None])  # rotations: either sign
    return cases + surface_cases()


def test_the_ports_path_is_the_cores_on_closed_forms_random_loops_and_the_surface(wide, live):
    """qd_core.js's ballPath and ballPieces against rotation_ball.path and BallPath.pieces: the same
    crossings, the points, exits and representatives to 1e-12 (the surface's band decided alike)."""
    wide.open(live.as_uri())
    cases = port_cases()
    found = wide.evaluate(
        f"{json.dumps([case.tolist() for case in cases])}.map((q) => {{ const core = window.qd.live.core, "
        "p = core.ballPath(q); return { ...p, pieces: core.ballPieces(p) }; })"
    )
    jumped = 0
    for n, (case, page) in enumerate(zip(cases, found)):
        expected = rotation_ball.path(case)
        assert page["crossings"] == expected.crossings.tolist(), n
        np.testing.assert_allclose(page["points"], expected.points, atol=1e-12, rtol=0, err_msg=str(n))
        np.testing.assert_allclose(np.reshape(page["exits"], (-1, 3)), expected.exits, atol=1e-12, err_msg=str(n))
        np.testing.assert_allclose(page["representatives"], expected.representatives, atol=1e-15, err_msg=str(n))
        assert len(page["pieces"]) == len(expected.pieces())
        for piece, reference in zip(page["pieces"], expected.pieces()):
            np.testing.assert_allclose(piece, reference, atol=1e-12, err_msg=str(n))
        jumped += len(expected.crossings) > 0
    assert jumped >= len(cases) // 3  # the cases jump, and some do not


@pytest.mark.parametrize(
    "quaternions, named",
    [
        ([[1, 0, 0, 0], [2.0, 0, 0, 0]], "quaternion 1 is not a unit quaternion: [2.0, 0.0, 0.0, 0.0] (length 2)"),
        ([[1, 0, 0, 0], [0, 0, 0, 0]], "quaternion 1 is no rotation: [0.0, 0.0, 0.0, 0.0]"),
        ([[1, 0, 0]], "expected a sequence of quaternions (n, 4)"),
        ([], "expected a sequence of quaternions (n, 4)"),
    ],
)
def test_the_port_refuses_what_the_core_refuses(wide, live, quaternions, named):
    wide.open(live.as_uri())
    with pytest.raises(ValueError):
        rotation_ball.path(quaternions)
    with pytest.raises(RuntimeError, match="RangeError") as raised:
        wide.evaluate(f"window.qd.live.core.ballPath({json.dumps(quaternions)})")
    assert named in str(raised.value)


# --- the lesson page --------------------------------------------------------------------------------


def drawn_at(ball, point):
    """Where the page must draw ball point p: its centre plus (right . p, -up . p) in pixels, the
    ball's radius being pi (the ball's own eyepoint, presentation.eyepoint)."""
    right, up, _ = eyepoint.view_axes(eyepoint.BALL_ELEVATION, eyepoint.BALL_AZIMUTH)
    scale = ball["radius"] / PI
    return np.array(ball["centre"]) + scale * np.array([np.dot(right, point), -np.dot(up, point)])


def chosen_frames(twin):
    """The start, the middle of each turn, each crossing and the frame before it, the end."""
    state = page_state(twin)
    crossings = [state["frame_start"] + n for n in state["ball"]["crossings"]]
    stops = state["stops"]
    middles = [(a + b) // 2 for a, b in zip(stops, stops[1:])]
    return sorted({state["frame_start"], *middles, *crossings, *(c - 1 for c in crossings), state["frame_end"]})


def test_the_lessons_ball_at_its_frames_is_the_movies(wide, lesson):
    """At each chosen frame (setFrame, as scrubbing and the step keys go) the page's marker is the
    movie's (ball_display.point_at of the scene's belt, what the inset's marker shows), drawn where
    the ball's eyepoint projects it; the count is the jumps up to that frame; the path drawn ends at
    the marker and holds every frame's point so far."""
    wide.open(lesson.url)
    belt = lesson.animated.belts[0]
    state = page_state(lesson)
    first = state["frame_start"]
    for frame in chosen_frames(lesson):
        wide.evaluate(f"window.qd.setFrame({frame})")
        ball = wide.evaluate("window.qd.ball()")
        assert ball["sample"] == frame - first
        np.testing.assert_allclose(ball["point"], ball_display.point_at(belt, frame), atol=1e-5, err_msg=str(frame))
        np.testing.assert_allclose(ball["marker"], drawn_at(ball, ball["point"]), atol=0.01)
        jumps = sum(first + n <= frame for n in state["ball"]["crossings"])
        assert ball["jumps"] == jumps and ball["count"] == ("1 jump" if jumps == 1 else f"{jumps} jumps")
        assert len(ball["dots"]) == 2 * jumps
        assert f"{ball['count']} to the opposite point" in wide.evaluate(
            "document.getElementById('ball').getAttribute('aria-label')"
        )
        drawn = np.concatenate(ball["drawn"])
        np.testing.assert_allclose(drawn[-1], ball["point"], atol=1e-12)
        assert len(drawn) == frame - first + 1 + 2 * jumps  # every frame's point, each exit and entry
    assert wide.console_errors() == []


def test_k_k_jumps_once_at_minus_one_and_k_k_k_k_twice_at_one(wide, lesson):
    """The ball preset's loops: after k k (360 degrees) q = -1 with one jump, the loop that cannot
    shrink; after k k k k (720 degrees) q = 1 with two, the loop that can; both at the centre."""
    wide.open(lesson.url)
    state = page_state(lesson)
    states = state["states"][state["belts"][0]]
    at_minus_one = next(n for n, s in enumerate(states) if s["q"][0] < -1 + 1e-9)
    for frame, q, jumps in ((state["frame_start"] + at_minus_one, -1.0, 1), (state["frame_end"], 1.0, 2)):
        wide.evaluate(f"window.qd.setFrame({frame})")
        ball, shown = wide.evaluate("window.qd.ball()"), wide.evaluate("window.qd.lesson.state()")
        assert shown["q"][0] == pytest.approx(q, abs=1e-9) and ball["jumps"] == jumps
        np.testing.assert_allclose(ball["point"], [0, 0, 0], atol=1e-6)
    np.testing.assert_allclose(np.reshape(state["ball"]["exits"], (-1, 3)), [[0, 0, PI]] * 2, atol=1e-6)


def test_the_step_keys_and_play_move_the_ball_with_the_frame(wide, lesson):
    wide.open(lesson.url)
    wide.evaluate("window.qd.lesson.next()")
    stepped = wide.evaluate("[window.qd.frame(), window.qd.ball().sample]")
    assert stepped[1] == stepped[0] - page_state(lesson)["frame_start"] > 0
    wide.evaluate("window.qd.play()")
    wide.evaluate("new Promise(done => setTimeout(done, 500))")
    wide.evaluate("window.qd.pause()")
    settle(wide)
    played = wide.evaluate("[window.qd.frame(), window.qd.ball().sample]")
    assert played[0] > stepped[0] and played[1] == played[0] - page_state(lesson)["frame_start"]


def test_taken_over_the_ball_goes_on_from_the_lessons_path(wide, lesson):
    """Paused at q = -1 after one jump, k k keyed live: the ball's path is the core's of the lesson's
    rotations up to the frame paused and the live frames after it; it ends at the centre after
    its second jump; resumed, the lesson's own ball is back."""
    wide.open(lesson.url)
    state = page_state(lesson)
    states = state["states"][state["belts"][0]]
    paused = next(n for n, s in enumerate(states) if s["q"][0] < -1 + 1e-9) + 5
    wide.evaluate(f"window.qd.setFrame({state['frame_start'] + paused})")
    wide.evaluate("window.qd.live.run('k k')")
    frames = wide.evaluate("window.qd.live.frames()")
    ball = wide.evaluate("window.qd.ball()")
    assert frames["paused"] == paused and ball["sample"] == paused + len(frames["q"]) - 1
    expected = rotation_ball.path([s["q"] for s in states[: paused + 1]] + frames["q"][1:])
    np.testing.assert_allclose(np.concatenate(ball["drawn"]), np.concatenate(expected.pieces()), atol=1e-9)
    assert ball["jumps"] == len(expected.crossings) == 2
    np.testing.assert_allclose(ball["point"], [0, 0, 0], atol=1e-6)
    wide.evaluate("window.qd.lesson.resume()")
    wide.evaluate("window.qd.lesson.pause()")
    settle(wide)
    back = wide.evaluate("window.qd.ball()")
    assert back["sample"] == wide.evaluate("window.qd.frame()") - state["frame_start"]
    assert wide.console_errors() == []


def test_the_ball_is_left_out_of_the_silhouette_and_a_lesson_without_it_draws_none(wide, lesson, tmp_path):
    wide.open(lesson.url + "#mask")
    assert wide.evaluate("getComputedStyle(document.getElementById('ball')).display") == "none"
    plain = Twin("hold-k", tmp_path)
    wide.open(plain.url)
    assert page_state(plain)["ball"] is None
    assert wide.evaluate("window.qd.ball()") is None
    assert wide.evaluate("getComputedStyle(document.getElementById('ball')).display") == "none"


# --- the live page ------------------------------------------------------------------------------------


def test_the_live_pages_ball_follows_the_keys(wide, live):
    """Keyed k k, the live page's ball has jumped once and stands at the centre (q = -1); k k more, twice
    (q = 1); its path is the core's of the frames keyed; a page without the flag draws none."""
    wide.open(live.as_uri())
    for program, jumps, q in (("k k", 1, -1.0), ("k k", 2, 1.0)):
        wide.evaluate(f"window.qd.live.run({program!r})")
        settle(wide)
        ball, frames = wide.evaluate("window.qd.ball()"), wide.evaluate("window.qd.live.frames()")
        assert frames["q"][-1][0] == pytest.approx(q, abs=1e-9) and ball["jumps"] == jumps
        assert ball["sample"] == len(frames["q"]) - 1
        expected = rotation_ball.path(frames["q"])
        np.testing.assert_allclose(np.concatenate(ball["drawn"]), np.concatenate(expected.pieces()), atol=1e-9)
        np.testing.assert_allclose(ball["marker"], drawn_at(ball, [0, 0, 0]), atol=0.01)
    assert wide.console_errors() == []


# --- as drawn ------------------------------------------------------------------------------------------


def screen(rgb):
    """Linear RGB as the page's sRGB, 0..255 (ball.js's css)."""
    return np.array([255 * (12.92 * c if c <= 0.0031308 else 1.055 * c ** (1 / 2.4) - 0.055) for c in rgb])


def contrast(a, b):
    la, lb = relative_luminance(np.array(a) / 255), relative_luminance(np.array(b) / 255)
    return (max(la, lb) + 0.05) / (min(la, lb) + 0.05)


def near(pixels, colour, tolerance=30):
    return np.max(np.abs(pixels - colour), axis=-1) <= tolerance


def boxes(browser, ids):
    return browser.evaluate(
        f"Object.fromEntries({json.dumps(ids)}.map((id) => document.getElementById(id)).filter((e) => e && "
        "getComputedStyle(e).display !== 'none' && e.getBoundingClientRect().width > 0).map((e) => { "
        "const r = e.getBoundingClientRect(); return [e.id, [r.left, r.top, r.right, r.bottom]]; }))"
    )


def controls(browser):
    return browser.evaluate(
        "Array.from(document.querySelectorAll('#controls > *, #panel button, #panel select, #panel input, #panel summary'))"
        ".filter((e) => e.checkVisibility() && e.getBoundingClientRect().width > 0)"  # not in a closed <details>
        ".map((e) => { const r = e.getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; })"
    )


def meet(a, b):
    return min(a[2], b[2]) - max(a[0], b[0]) > 0.5 and min(a[3], b[3]) - max(a[1], b[1]) > 0.5


#: The box of what the ball draws, its labels and its count included (CSS pixels): the svg's content,
#: not its element (whose box is the room the page gives it).
CONTENT = (
    "(() => { const b = document.getElementById('ball').getBBox(), m = document.getElementById('ball').getScreenCTM(); "
    "return [m.e + b.x * m.a, m.f + b.y * m.d, m.e + (b.x + b.width) * m.a, m.f + (b.y + b.height) * m.d]; })()"
)


@pytest.mark.parametrize("size", [(1280, 720), (1024, 768), (1920, 1080), (600, 900), (390, 844)])
def test_the_ball_is_drawn_where_expected_in_its_colours_clear_of_the_rest(lesson, size, tmp_path):
    """At the hold after one jump: in the screenshot the outline circles the ball's centre, the
    marker and the two dots stand where the page says in their colours, the path's colour lies
    between them; path, dots, marker and outline stand 3:1 from the backdrop, the labels and the
    count 4.5:1 and are at least 24 px; the ball's drawing (labels and count included) lies in the
    window and clear of the captions, the readout, the inset and every control; wide, it stands at
    the view's right above the inset, narrow under the controls."""
    browser = Browser(*size)
    try:
        browser.open(lesson.url)
        state = page_state(lesson)
        states = state["states"][state["belts"][0]]
        at_minus_one = next(n for n, s in enumerate(states) if s["q"][0] < -1 + 1e-9)
        browser.evaluate(f"window.qd.setFrame({state['frame_start'] + at_minus_one + 10})")
        browser.evaluate("document.getElementById('ball').scrollIntoView({block: 'nearest'})")
        settle(browser)
        ball = browser.evaluate("window.qd.ball()")
        shot = tmp_path / f"ball-{size[0]}x{size[1]}.png"
        pixels = np.round(255 * read_png(browser.screenshot(str(shot)))[::-1, :, :3])  # top row first
        colours = {name: screen(rgb) for name, rgb in state["ball"]["colours"].items()}

        def at(point, radius=1):
            x, y = np.round(point).astype(int)
            return pixels[y - radius : y + radius + 1, x - radius : x + radius + 1].reshape(-1, 3)

        assert near(at(ball["marker"], 2), colours["marker"]).all()
        assert len(ball["dots"]) == 2
        for dot in ball["dots"]:
            assert near(at(dot, 1), colours["jump"]).mean() > 0.5 or near(at(dot, 1), colours["marker"]).all()
        centre, radius = np.array(ball["centre"]), ball["radius"]
        angles = np.linspace(0, 2 * PI, 72, endpoint=False)
        rim = [
            near(at(centre + radius * np.array([math.cos(a), math.sin(a)]), 1), colours["outline"], 40).any()
            for a in angles
        ]
        assert np.mean(rim) > 0.9  # the outline, but where the path and the dots cross it
        between = (np.array(ball["dots"][0]) + np.array(ball["marker"])) / 2  # on the k diameter: the path
        assert near(at(between, 1), colours["path"], 40).any()
        for name in ("path", "jump", "marker", "outline"):
            assert contrast(colours[name], BACKDROP) >= 3, name
        for rgb in state["ball"]["labels"].values():
            assert contrast(screen(rgb), BACKDROP) >= 4.5
        texts = browser.evaluate(
            "Array.from(document.querySelectorAll('#ball text')).map((t) => [t.textContent, getComputedStyle(t).fill, "
            "t.getScreenCTM().a * parseFloat(getComputedStyle(t).fontSize)])"
        )
        assert sorted(t[0] for t in texts) == ["1 jump", "i", "j", "k"]
        assert min(t[2] for t in texts) >= 24 - 0.01
        count_fill = next(t[1] for t in texts if t[0] == "1 jump")
        assert contrast([int(c) for c in count_fill[4:-1].split(",")], BACKDROP) >= 4.5
        drawing = browser.evaluate(CONTENT)
        width, height = browser.evaluate(
            "[document.documentElement.scrollWidth, document.documentElement.scrollHeight]"
        )
        assert drawing[0] >= 0 and drawing[2] <= width and drawing[1] >= 0 and drawing[3] <= height
        others = boxes(browser, ["caption", "subtitle", "typeset", "inset-frame", "controls", "panel"])
        assert "inset-frame" in others and "typeset" in others
        clashes = [name for name, box in others.items() if meet(drawing, box)]
        clashes += [box for box in controls(browser) if meet(drawing, box)]
        assert clashes == []
        view = boxes(browser, ["view"])["view"]
        one_column = size[0] < 700 or size[0] <= size[1]
        if one_column:
            assert drawing[1] >= others["controls"][3] - 0.5  # under the lesson's controls
        else:
            inset = others["inset-frame"]
            assert drawing[3] <= inset[1] and centre[0] > (view[0] + view[2]) / 2  # at the right, above the inset
            assert 2 * radius >= 0.5 * (inset[2] - inset[0])
        assert browser.console_errors() == []
    finally:
        browser.close()


def test_the_live_pages_ball_is_under_its_controls_in_its_colours(live, tmp_path):
    browser = Browser(1280, 720)
    try:
        browser.open(live.as_uri())
        browser.evaluate("window.qd.live.run('k k')")
        settle(browser)
        ball = browser.evaluate("window.qd.ball()")
        pixels = np.round(255 * read_png(browser.screenshot(str(tmp_path / "live.png")))[::-1, :, :3])
        x, y = np.round(ball["marker"]).astype(int)
        data = json.loads(browser.evaluate("document.getElementById('qd-live').textContent"))["ball"]
        assert near(pixels[y - 2 : y + 3, x - 2 : x + 3], screen(data["colours"]["marker"])).all()
        drawing = browser.evaluate(CONTENT)
        assert all(not meet(drawing, box) for box in controls(browser))
        panel = boxes(browser, ["panel", "readout"])
        assert panel["panel"][0] <= drawing[0] and drawing[2] <= panel["panel"][2] and drawing[3] <= 720
        assert not meet(drawing, panel["readout"])
        assert ball["radius"] >= 90
        assert browser.console_errors() == []
    finally:
        browser.close()
