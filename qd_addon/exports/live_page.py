"""The live page: the demonstrator itself in a browser, one HTML file that works offline.

Where the web twin plays back a baked animation, the live page computes it: its script
(``assets/web/qd_core.js``) ports the closed-form belt (section 4.2, eq. 13-14), the regulated
demonstrator (sections 4.1, 4.3, 5.1), its pacing, the program language, the step captions and
the typeset readout, and the page (``live.html``, ``live.js``, ``live.css``) keys i, j, k, -i,
-j, -k, reset, belt trick and hold as the student presses them. What the script cannot compute
comes from the scene, as data: the camera, the belt's shape and placement, the tag's and the
stand's triangles with their materials' colours, the pace, the readout's glyph advances and how
it writes its exponent's angle (the belt's Readout Angles), and, when the scene has a rotation
ball following the demonstrator (--rotation-ball), how it is drawn (the page computes its path
as the core's ``rotation_ball.path`` does).
three.js is inlined as ES modules in data: URLs, as in the twin.
"""

import dataclasses
import json
import math
import re

import numpy as np

from ..blender import lookup
from . import web_twin

#: The three.js modules the live page imports.
THREE_MODULES = ("three", "three/addons/controls/OrbitControls.js")
MAX_BYTES = 2_000_000


def _triangles(obj, matrix):
    """The mesh's triangles as flat vertex positions (``matrix`` applied) and a linear RGB colour
    per triangle, its material's viewport colour."""
    mesh = obj.data
    mesh.calc_loop_triangles()
    positions = np.empty(3 * len(mesh.vertices))
    mesh.vertices.foreach_get("co", positions)
    positions = positions.reshape(-1, 3) @ np.array(matrix)[:3, :3].T + np.array(matrix)[:3, 3]
    indices = np.empty(3 * len(mesh.loop_triangles), dtype=np.int64)
    mesh.loop_triangles.foreach_get("vertices", indices)
    slots = np.empty(len(mesh.loop_triangles), dtype=np.int64)
    mesh.loop_triangles.foreach_get("material_index", slots)
    palette = [
        list(material.diffuse_color[:3]) if material is not None else [0.8, 0.8, 0.8] for material in mesh.materials
    ] or [[0.8, 0.8, 0.8]]
    return {
        "positions": [round(float(c), 5) for c in positions[indices].ravel()],
        "colours": [palette[min(slot, len(palette) - 1)] for slot in slots.tolist()],
    }


def scene_data(scene, pace, program=""):
    """What the page needs from a built scene with one demonstrator (see the module docstring);
    ValueError for a scene without a camera or a belt."""
    belts = lookup.belts(scene)
    if scene.camera is None or not belts:
        raise ValueError("the live page needs a scene with a camera and a demonstrator")
    belt = belts[0]
    tag = lookup.tag_of(belt)
    identity = np.eye(4)
    stand = belt.parent
    placement = np.array(belt.matrix_world, dtype=float)
    return {
        "camera": web_twin._camera(scene, {belt.name: [placement]}),
        "size": [scene.render.resolution_x, scene.render.resolution_y],
        "belt": web_twin.belt_shape(belt),
        "tag": _triangles(tag, identity) if tag is not None else None,
        "stand": _triangles(stand, np.array(stand.matrix_world))
        if stand is not None and stand.type == "MESH"
        else None,
        "axes": {axis: web_twin._material_colour(f"QD Axis {axis}", [0.5, 0.5, 0.5]) for axis in "ijk"},
        "inset": {"backdrop": web_twin._material_colour("QD Inset", [0.6, 0.62, 0.66])},
        "pace": {field.name: getattr(pace, field.name) for field in dataclasses.fields(pace)},
        "program": program,
        "readout": web_twin.readout_layout(),
        "readout_angles": belt.qd.readout_angles,
        "ball": web_twin.ball_look(scene, belt),
    }


def _asset(name):
    return (web_twin.PAGE_ASSETS / name).read_text(encoding="utf-8")


def page(data, title):
    """The live page's HTML: the page's assets, three.js (the extension's, checked) and the
    scene's data, inlined."""
    problem = web_twin.three_problem()
    if problem:
        raise ValueError(problem)
    sources = web_twin._three_sources()
    imports = {"imports": {name: web_twin._module_url(sources[name]) for name in THREE_MODULES}}
    imports["imports"].update(web_twin.page_modules())
    fills = {
        "TITLE": web_twin.html_text(title),
        "STYLE": _asset("live.css"),
        "IMPORTMAP": web_twin.script_json(imports),
        "KEYS": _asset("keys.html"),
        "DATA": web_twin.script_json(data),
        "SCRIPT": web_twin._script_text(_asset("live.js")),
    }
    return re.sub(r"<!--QD:([A-Z]+)-->", lambda match: fills[match.group(1)], _asset("live.html"))


def read_data(html):
    """The scene's data in a written live page; ValueError if it has none."""
    match = re.search(r'<script type="application/json" id="qd-live">(.*?)</script>', html, re.S)
    if match is None:
        raise ValueError("the page has no qd-live data")
    return json.loads(match.group(1))


def verify(path):
    """Read a written live page back: its data decodes, its size is within MAX_BYTES; ValueError."""
    size = path.stat().st_size
    if size > MAX_BYTES:
        raise ValueError(f"the live page is {size} bytes, more than {MAX_BYTES}")
    data = read_data(path.read_text(encoding="utf-8"))
    if not (data["belt"]["samples"] >= 2 and math.isfinite(data["camera"]["fov"])):
        raise ValueError("the live page's data did not read back")
    return data
