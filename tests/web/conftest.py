"""Fixtures for the browser tests: a headless Chromium, and twins of presets beside the live scenes
they were made from (for Blender's own renders of the same frames).

These tests need Chromium, and npm for re-creating the vendored three.js (scripts/setup_web_tests.sh
installs both); they run only when named (``pytest tests/web``, as .ci/run does) and fail, not
skip, when either is missing.
"""

from pathlib import Path

import bpy
import numpy as np
import pytest

from qd_addon.blender import animation
from qd_addon.pipeline import presets, scene, web
from qd_addon.presentation import typeset
from tests.pipeline.conftest import read_png
from tests.web.browser import Browser

SIZE = (320, 180)  # the browser's viewport and Blender's mask renders
RESOLUTION = (1280, 720)  # the scene's: the twin's interpolation is held within half a pixel of it


@pytest.fixture(autouse=True)
def registered(addon):
    yield addon


@pytest.fixture(scope="module")
def browser():
    started = Browser(*SIZE)
    yield started
    started.close()


@pytest.fixture(scope="module")
def wide():
    """A headless Chromium at 1280x720, the movies' size."""
    started = Browser(1280, 720)
    yield started
    started.close()


class Twin:
    """A preset's twin, written by the pipeline, and the live scene it was made from."""

    def __init__(self, program, folder):
        self.program = program
        self.scene, self.preset, self.animated = scene.build_scene(
            scene.SceneOptions(program=program, resolution=RESOLUTION)
        )
        self.path = Path(folder) / f"{program}.html"
        self.written = web.write_twin(self.scene, self.preset, self.animated, self.path)
        self.url = self.path.as_uri()

    def blender_mask(self, frame, folder):
        """Blender's Workbench render of ``frame`` at SIZE: the belts and tags alone, True where drawn."""
        shown = {belt.name for belt in _belts(self.scene)} | {belt.qd.tag.name for belt in _belts(self.scene)}
        hidden = {obj.name: obj.hide_render for obj in self.scene.objects}
        keyed = [
            curve
            for obj in self.scene.objects
            for curve in animation.fcurve_collection(obj)
            if curve.data_path == "hide_render" and not curve.mute
        ]  # the captions' visibility
        render = self.scene.render
        saved = (render.resolution_percentage, render.film_transparent, self.scene.display.render_aa)
        try:
            for curve in keyed:
                curve.mute = True
            for obj in self.scene.objects:
                obj.hide_render = obj.name not in shown
            render.resolution_percentage = round(100 * SIZE[0] / RESOLUTION[0])
            render.film_transparent, self.scene.display.render_aa = True, "OFF"
            render.image_settings.file_format, render.image_settings.color_mode = "PNG", "RGBA"
            self.scene.frame_set(frame)
            render.filepath = str(Path(folder) / f"blender-{self.program}-{frame}.png")
            bpy.ops.render.render(write_still=True)
            return read_png(render.filepath)[..., 3] > 0.5
        finally:
            for curve in keyed:
                curve.mute = False
            for obj in self.scene.objects:
                obj.hide_render = hidden[obj.name]
            render.resolution_percentage, render.film_transparent, self.scene.display.render_aa = saved


class Scene(Twin):
    """A program's scene alone (no page), for Blender's renders of its frames."""

    def __init__(self, text):
        self.program = text.replace(" ", "_")
        self.scene, self.preset, self.animated = scene.build_scene(
            scene.SceneOptions(program=text, resolution=RESOLUTION)
        )


def _belts(built):
    return [obj for obj in built.objects if obj.qd.role == "BELT"]


def page_mask(browser, twin, frame, folder):
    """The page's silhouette of ``frame`` (open in its mask view: white belts and tags on black)."""
    browser.evaluate(f"window.qd.setFrame({frame})")
    return read_png(browser.screenshot(str(Path(folder) / f"page-{twin.program}-{frame}.png")))[..., 0] > 0.5


def iou(a, b):
    return np.logical_and(a, b).sum() / max(np.logical_or(a, b).sum(), 1)


@pytest.fixture(scope="module", params=["fig2", "hold-k", "default"])
def twin(request, tmp_path_factory):
    return Twin(request.param, tmp_path_factory.mktemp(request.param))


def frames_to_check(twin):
    """Frames worth checking: the start, each still state, the middle of each motion, and frames
    the page blends between morph targets (halfway between kept frames, across the animation)."""
    state = twin_state(twin)
    stops = state["stops"]
    middles = [(a + b) // 2 for a, b in zip(stops, stops[1:])]
    kept = next(iter(state["keyframes"].values()))
    gaps = [(a, b) for a, b in zip(kept, kept[1:]) if b - a >= 2]
    blended = [(a + b) // 2 for a, b in gaps[len(gaps) // 4 :: max(1, len(gaps) // 4)][:3]]
    return sorted({presets.key_frames(twin.scene, twin.animated, twin.preset)["best"], *stops, *middles, *blended})


def twin_state(twin):
    from qd_addon.exports import web_twin

    return web_twin.read_page(twin.path.read_text(encoding="utf-8"))[2]


def inset_backdrop(browser, folder, backdrop, corner="top"):
    """The share of the inset's square (the view's top or bottom right ``corner``, 0.3 of its
    smaller side, 0.03 of its height from the edges) in the inset's backdrop colour (linear RGB),
    in a screenshot."""
    pixels = read_png(browser.screenshot(str(Path(folder) / "inset.png")))[::-1, :, :3]  # top row first
    left, top, width, height = browser.evaluate(
        "(() => { const r = document.getElementById('view').getBoundingClientRect(); "
        "return [r.left, r.top, r.width, r.height].map(Math.round); })()"
    )
    side, margin = round(0.3 * min(width, height)), round(0.03 * height)
    y = top + margin if corner == "top" else top + height - margin - side
    corner = pixels[y : y + side, left + width - margin - side : left + width - margin]
    screen = np.array(backdrop) ** (1 / 2.2)  # linear to the screen's sRGB, near enough
    return float(np.mean(np.max(np.abs(corner - screen), axis=2) < 0.08))


KEY_CODES = {"ArrowRight": 39, "ArrowLeft": 37, "ArrowUp": 38, "ArrowDown": 40, "PageDown": 34, "PageUp": 33}
KEY_CODES.update({" ": 32, "Escape": 27, "Tab": 9, "Enter": 13, "Home": 36, "End": 35, "+": 187, ",": 188, ".": 190})


def key(browser, name, shift=False):
    """A real key press through the DevTools protocol (keyDown with its text, keyUp): a letter, or
    a key named as KeyboardEvent.key names it ("ArrowRight", "PageDown", " ", "Escape", "Tab")."""
    if len(name) == 1 and name.isalpha():
        typed, code, virtual = (name.upper() if shift else name), f"Key{name.upper()}", ord(name.upper())
    else:
        typed, virtual = name, KEY_CODES[name]
        code = {" ": "Space", "+": "Equal", ",": "Comma", ".": "Period"}.get(name, name)
    text = typed if len(typed) == 1 else ""
    for kind in ("keyDown", "keyUp"):
        browser.call(
            "Input.dispatchKeyEvent",
            type=kind if text or kind == "keyUp" else "rawKeyDown",
            key=typed,
            code=code,
            text=text if kind == "keyDown" else "",
            modifiers=8 if shift else 0,
            windowsVirtualKeyCode=virtual,
        )


def click(browser, selector):
    """A real mouse click at the middle of the element ``selector`` names (scrolled into view)."""
    x, y = browser.evaluate(
        f"(() => {{ const e = document.querySelector({selector!r}); e.scrollIntoView({{block: 'nearest'}}); "
        "const r = e.getBoundingClientRect(); return [r.x + r.width / 2, r.y + r.height / 2]; })()"
    )
    for kind in ("mousePressed", "mouseReleased"):
        browser.call("Input.dispatchMouseEvent", type=kind, x=x, y=y, button="left", clickCount=1)


def settle(browser, frames=2):
    """Wait for the page to draw ``frames`` animation frames."""
    browser.evaluate(
        f"new Promise(done => {{ let n = {frames}; const next = () => --n ? requestAnimationFrame(next) : done(); "
        "requestAnimationFrame(next); })"
    )


def shown_readout(browser, selector):
    """The typeset readout an SVG shows: [character, bold, x, y, font size] a glyph, as set."""
    return browser.evaluate(
        f"Array.from(document.querySelectorAll('{selector} text')).map(t => [t.textContent, "
        "t.getAttribute('font-weight') === 'bold', +t.getAttribute('x'), -t.getAttribute('y'), "
        "+t.getAttribute('font-size')])"
    )


def assert_shows_readout(shown, w, angles):
    """``shown`` (``shown_readout``) is typeset.readout(w, angles=...), glyph for glyph."""
    expected = typeset.readout(w, angles=angles)
    assert [(g[0], g[1]) for g in shown] == [(g.character, g.style == "bold") for g in expected], (angles, w)
    np.testing.assert_allclose([g[2:] for g in shown], [[g.x, g.y, g.scale] for g in expected], atol=1e-9)
