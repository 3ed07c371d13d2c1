"""A web twin of a keyed scene: one HTML file that plays the lesson in a browser.

The scene's meshes go through Blender's own glTF exporter as a .glb: every driven mesh (a
belt, a Dirac rig's belts) as morph targets, kept only at the frames that linear blending
between them cannot redraw within TOLERANCE_PIXELS of the scene's camera, at 1280 pixels wide
or more (``presentation.morph_keys``), without normals (the page shades from the surface), and
every mesh's transform as node animation sampled each frame. The per-frame state (q, w and
the readout's text for each belt, as the movie keys and prints it), the captions (WebVTT),
the camera (its path, when it moves), the frames where each state is reached and held, what
taking over needs (the lead belt's shape, settings and pace, its nodes in the .glb) and, when a
rotation ball follows the lead belt, its point a frame and its jumps (``ball_of``; the page draws
the ball, whose meshes stay out of the .glb) go beside it as JSON, with the narration's cues and sound (an MP3, as given) when the lesson has
them. The page (``assets/web``) and three.js, as ES modules in data: URLs (browsers block
modules loaded from file://), are inlined with the .glb (gzipped: a third smaller, which Draco
is not, since it leaves morph targets as they are) into one file that opens offline.

A twin's bounds are checked before any frame is set: the shaped meshes' vertices at every frame
come from their kinds (``mesh_shapes`` of the frame's ``shape_state``, the vertices the handlers
would write), which is enough to choose their morph targets; a twin past MAX_FRAMES, past
MAX_CHUNKS copies of MAX_TARGETS, or past MAX_GLB_BYTES is refused then (ValueError). Frames are
then set for the meshes' world matrices alone.

The work happens on temporary copies in a scene of their own, removed afterwards: the scene is
left as it was. ``twin_parts`` returns the pieces, ``page`` assembles them,
``verify`` decodes a written page and checks it.
"""

import base64
import contextlib
import dataclasses
import functools
import gzip
import hashlib
import itertools
import json
import math
import os
import re
import struct
import tempfile
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import bpy
import numpy as np

from .. import handlers, safe_write, timeline
from ..blender import animation, lookup, materials, roles
from ..core import quat, rotation_ball
from ..core.belt import as_belt_state
from ..kinds import ball_display
from ..presentation import captions, eyepoint, morph_keys, typeset

THREE_VERSION = "0.160.0"
THREE_INTEGRITY = (
    "sha512-DLU8lc0zNIPkM7rH5/e1Ks1Z8tWCGRq6g8mPowdDJpw1CFBJMU7UoJjC6PefXW7z//SSl0b2+"
    "GCw14LB+uDhng=="
)  # npm's dist.integrity of three-<THREE_VERSION>.tgz, checked by scripts/vendor_three.sh
#: The import specifiers the page uses: their files in the three package and those files' sha256.
THREE_MODULES = {
    "three": ("build/three.module.min.js", "3e690ac7d180b0aadf0891bea39eec643e29e2d3e75c99b18689518665f69ba6"),
    "three/addons/utils/BufferGeometryUtils.js": (
        "examples/jsm/utils/BufferGeometryUtils.js",
        "9be041e96308775d00e2695cc607645b9a9b64fd7c0e759dd8f7c00a8d92becb",
    ),
    "three/addons/loaders/GLTFLoader.js": (
        "examples/jsm/loaders/GLTFLoader.js",
        "d073b438e6a07e1359741dd5d6c76c953420cc0d4fd84eb1bdde94315540e6a3",
    ),
    "three/addons/controls/OrbitControls.js": (
        "examples/jsm/controls/OrbitControls.js",
        "5a44a9e86a2a0fb11933eed69bc2cd33c76a496854c1aed6ed776efa87d7b064",
    ),
}
#: The pages' own modules by import specifier: the port of the core, the opening view, the live demonstrator,
#: the rotation ball.
PAGE_MODULES = {
    "qd/core": "qd_core.js",
    "qd/view": "view.js",
    "qd/demonstrator": "demonstrator.js",
    "qd/ball": "ball.js",
}
PAGE_ASSETS = Path(__file__).resolve().parents[2] / "assets" / "web"
#: Vendored into the extension (gzipped, beside its MIT licence) by scripts/vendor_three.sh, so
#: that an installed zip exports with no repository and no network.
THREE_FOLDER = PAGE_ASSETS / f"three-{THREE_VERSION}"
TOLERANCE_PIXELS = 0.9  # under a pixel, with room to spare, at the render size or MEASURE_WIDTH
MEASURE_WIDTH = 1280
#: three.js gives each morph target a texture layer and a vertex uniform (its weight): WebGL 2 guarantees
#: 256 of each, and the shader needs some uniforms of its own; many GPUs allow 1024 or more.
MAX_TARGETS = 200  # morph targets a mesh of the .glb: what every WebGL 2 device can blend
MAX_CHUNKS = 12  # copies of one belt, each with its own targets and shown only in its time
MAX_FRAMES = 108_000  # an hour at 30 fps
#: The page carries the .glb as base64 text, which the browser reads into one string: V8 (Chromium,
#: Node) holds at most 2**29 - 24 characters in one, and the base64 of 2**28 bytes, gzipped or not, is
#: within that.
MAX_GLB_BYTES = 2**28
#: The bytes of a shaped mesh's recent states' vertices (and as many of their pixels) kept while
#: its morph targets are found: a few thousand states of a belt of the default samples.
SHAPES_BYTES = 2**26
READOUTS_HELD = 1024  # distinct states whose readout text is kept


def _vendored(path, folder=None):
    """A vendored three.js file's bytes, or None when it is missing or not whole gzip data."""
    try:
        return gzip.decompress(((folder or THREE_FOLDER) / f"{path}.gz").read_bytes())
    except (OSError, EOFError, zlib.error):  # unreadable; truncated; a damaged deflate stream
        return None


def three_problem(folder=None):
    """None when the vendored three.js is whole and the pinned release, else a sentence saying
    which file is wrong."""
    folder = folder or THREE_FOLDER
    for path, digest in THREE_MODULES.values():
        data = _vendored(path, folder)
        if data is None or hashlib.sha256(data).hexdigest() != digest:
            state = "missing or unreadable" if data is None else "not the pinned release"
            return (
                f"three.js {THREE_VERSION}: {folder / path}.gz is {state}; reinstall the extension "
                f"(or run scripts/vendor_three.sh in the qd repository)"
            )
    return None


#: The captions of the page (captions/x.vtt): the one place their name is made.
CAPTIONS_SUFFIX = ".vtt"
SOUND_TYPE = "audio/mpeg"  # what a page's sound is: MP3 plays in every browser


def captions_path(path):
    """Where a page at ``path`` keeps its captions (WebVTT): the captions folder beside it, as a
    movie's subtitles (``captions.subtitle_file``)."""
    return captions.subtitle_file(path, CAPTIONS_SUFFIX)


@dataclass
class Parts:
    """What a twin is made of: the .glb bytes, the state (JSON-ready), the captions' WebVTT text
    and, for a narrated lesson, the narration's WebVTT text and its sound (MP3 bytes)."""

    glb: bytes
    state: dict
    vtt: str
    subtitles: str | None = None
    sound: bytes | None = None


# --- sampling the scene ---------------------------------------------------------------------


def _exported_meshes(scene):
    """The meshes a viewer sees: visible in renders, with faces; not the readouts (the page
    prints those) nor text (the captions), nor what rides with the camera (a corner inset: the
    page's camera turns freely), nor a rotation ball's parts (the page draws the ball itself)."""
    return [
        obj
        for obj in scene.objects
        if obj.type == "MESH"
        and not obj.hide_render
        and obj.get("qd_belt") is None
        and len(obj.data.polygons) > 0
        and not _under(obj, lambda parent: parent == scene.camera or parent.qd.role == ball_display.ROLE)
    ]


def _under(obj, found):
    """Whether one of ``obj``'s parents, or theirs, is ``found``."""
    parent = obj.parent
    while parent is not None:
        if found(parent):
            return True
        parent = parent.parent
    return False


def _shape_sources(scene, meshes):
    """{name: (kind, driven object)} of the meshes among ``meshes`` that the add-on rewrites every frame."""
    found = handlers.driven(scene)
    names = {obj.name for obj in meshes}
    return {
        shape.name: (kind, obj)
        for kind in handlers.KINDS
        for obj in found[kind.ROLE]
        for shape in kind.bake_targets(obj)[0]
        if shape.name in names
    }


class _Shapes(Sequence):
    """One shaped mesh's vertices at each frame, as its kind draws them (``mesh_shapes``) from its
    state at that frame (``shape_state``), computed when asked and never by setting a frame: the
    frames of one state share one array (a hold costs one), the last ``held`` states kept (about
    SHAPES_BYTES)."""

    def __init__(self, name, kind, obj, frames):
        self.name, self.states = name, [kind.shape_state(obj, frame) for frame in frames]

        def drawn(state):
            return {shape.name: vertices for shape, vertices in kind.mesh_shapes(obj, state).items()}

        one_state = sum(vertices.nbytes for vertices in drawn(self.states[0]).values())
        self.held = max(16, SHAPES_BYTES // max(one_state, 1))
        self.drawn = functools.lru_cache(maxsize=self.held)(drawn)

    def __len__(self):
        return len(self.states)

    def __getitem__(self, n):
        return self.drawn(self.states[n])[self.name]

    def moved(self, n):
        """Whether frame n's vertices differ from frame n - 1's (by more than 1e-6)."""
        if self.states[n] == self.states[n - 1]:
            return False
        return float(np.max(np.abs(self[n] - self[n - 1]))) > 1e-6


def _morph_keyframes(scene, meshes, frames):
    """{name: (shapes, kept frame indices)} of each shaped mesh, from its kind's states and with
    its world matrix as it is now (no frame is set): ValueError, as soon as it is found, naming
    the mesh, the bound and the frame that passes it, for a mesh that needs more morph targets
    than a twin may have."""
    projection, size = _projection(scene)
    most = MAX_TARGETS + (MAX_CHUNKS - 1) * (MAX_TARGETS - 1)  # the chunks share their ends
    found = {}
    for name, (kind, obj) in _shape_sources(scene, meshes).items():
        shapes = _Shapes(name, kind, obj, frames)
        keep = _keyframes(shapes, np.array(scene.objects[name].matrix_world, dtype=float), projection, size, most)
        if len(keep) > most:
            raise ValueError(
                f"{name} needs more than {most} morph targets to stay within {TOLERANCE_PIXELS} px by frame "
                f"{frames[keep[-1]]} of {frames[0]} to {frames[-1]}; a web twin has at most {most} "
                f"({MAX_CHUNKS} copies of a mesh of {MAX_TARGETS} each, what every WebGL 2 device can "
                f"blend): shorten the program"
            )
        found[name] = shapes, keep
    return found


def glb_bytes_at_least(meshes, frames, keyframes):
    """The least the .glb of ``meshes`` holds, in bytes, once their copies are made (``keyframes``:
    ``_morph_keyframes``): for each copy a time and its world matrix's 10 floats a frame, its
    morph targets' weights a frame and their vertices, and its own vertices' positions and normals."""
    total = 0
    for obj in meshes:
        vertices = len(obj.data.vertices)
        for run in chunks(keyframes[obj.name][1]) if obj.name in keyframes else [[]]:
            total += 4 * len(frames) * (11 + len(run)) + 12 * vertices * (2 + len(run))
    return total


def _check_size(meshes, frames, keyframes):
    size = glb_bytes_at_least(meshes, frames, keyframes)
    if size > MAX_GLB_BYTES:
        raise ValueError(
            f"the twin's glTF would hold at least {size / 2**20:,.1f} MB, more than the "
            f"{MAX_GLB_BYTES / 2**20:,.1f} MB a browser can read from one page: shorten the program or "
            f"give the belts fewer samples"
        )


def _sample(scene, frames, meshes, shapes, belts, frame_done):
    """Per frame: every mesh's world matrix, each belt's w, whether anything moved (``shapes``:
    the shaped meshes' ``_Shapes``) and the camera's world matrix. ``frame_done()`` after each frame."""
    matrices = {obj.name: np.empty((len(frames), 4, 4)) for obj in meshes}
    geodesics = {belt.name: [] for belt in belts}
    moving = np.zeros(len(frames), dtype=bool)
    cameras = np.empty((len(frames), 4, 4))
    for n, frame in enumerate(frames):
        scene.frame_set(frame)
        cameras[n] = np.array(scene.camera.matrix_world, dtype=float)
        for obj in meshes:
            matrices[obj.name][n] = np.array(obj.matrix_world, dtype=float)
        moving[n] = n > 0 and (
            any(np.max(np.abs(m[n] - m[n - 1])) > 1e-6 for m in matrices.values())
            or any(shape.moved(n) for shape in shapes)
        )
        for belt in belts:
            geodesics[belt.name].append(as_belt_state(animation.geodesic_at(belt, frame)))
        frame_done()
    return matrices, geodesics, moving, cameras


def _projection(scene):
    """The world-to-pixel projection of the scene's camera, at its render size or, if that is
    smaller, MEASURE_WIDTH pixels wide (the twin is watched at any size): (4x4, size)."""
    render = scene.render
    width = render.resolution_x * render.resolution_percentage / 100
    height = render.resolution_y * render.resolution_percentage / 100
    scale = max(1.0, MEASURE_WIDTH / width)
    size = (round(width * scale), round(height * scale))
    camera = scene.camera
    matrix = camera.calc_matrix_camera(
        bpy.context.evaluated_depsgraph_get(),
        x=size[0],
        y=size[1],
        scale_x=render.pixel_aspect_x,
        scale_y=render.pixel_aspect_y,
    )
    return np.array(matrix, dtype=float) @ np.array(camera.matrix_world.inverted(), dtype=float), size


def _pixels(rows, size, points):
    """The pixel positions (2, n) of ``points`` (n, 3) under ``rows``: the x, y and depth rows of
    the world-to-pixel projection of their object's world matrix, (3, 4)."""
    homogeneous = rows[:, :3] @ points.T
    homogeneous += rows[:, 3:]
    depth = np.maximum(homogeneous[2], 1e-9)  # behind the camera: far off the screen
    return (homogeneous[:2] / depth + 1.0) * (0.5 * np.asarray(size, dtype=float)[:, None])


def _keyframes(positions, world_matrix, projection, size, most):
    """The frame indices to keep as morph targets of one mesh (``positions``: its ``_Shapes``), at
    most one past ``most`` (see presentation.morph_keys)."""
    rows = (projection @ world_matrix)[[0, 1, 3]]

    @functools.lru_cache(maxsize=positions.held)
    def true_pixels(c):
        return _pixels(rows, size, positions[c])

    def pixel_error(c, points):
        dx, dy = _pixels(rows, size, points) - true_pixels(c)
        return float(np.sqrt(np.max(dx * dx + dy * dy)))

    return morph_keys.keyframes(positions, TOLERANCE_PIXELS, pixel_error, most)


# --- the temporary copies that are exported -------------------------------------------------


def chunks(keep, most=MAX_TARGETS):
    """The kept frames (indices, in order) split into runs of at most ``most``, each starting on
    the last frame of the one before: a copy of the mesh a run, shown only during its frames."""
    runs, start = [], 0
    while True:
        runs.append(keep[start : start + most])
        if start + most >= len(keep):
            return runs
        start += most - 1


def _shown(matrices, frames, window):
    """The world matrices with the scale made 0 at the frames outside ``window`` (first, last)."""
    first, last = window
    hidden = np.diag([0.0, 0.0, 0.0, 1.0])
    return [m if first <= f <= last else m @ hidden for f, m in zip(frames, matrices)]


def _copy_for_export(obj, collection, frames, matrices, positions=None, keep=None):
    """An unparented copy of ``obj`` keyed with its world matrices, and with ``positions[keep]``
    as shape keys blended linearly between their frames when given."""
    copy = obj.copy()
    copy.data = obj.data.copy()  # a mesh of its own: three.js names a shared mesh after one of its nodes
    copy.constraints.clear()
    copy.animation_data_clear()
    copy.parent = None
    copy.qd.role = roles.NONE  # the handlers leave it alone
    collection.objects.link(copy)
    copy.rotation_mode = "QUATERNION"
    decomposed = [_decompose(m) for m in matrices]
    channels = {}
    for part, path in enumerate(("location", "rotation_quaternion", "scale")):
        values = np.array([d[part] for d in decomposed])
        channels.update({(path, index): (frames, values[:, index]) for index in range(values.shape[1])})
    animation.keyframe_values(copy, channels)
    if positions is not None:
        copy.data.attributes["position"].data.foreach_set("vector", positions[keep[0]].ravel())
        copy.shape_key_add(name="Basis", from_mix=False)
        weights = {}
        for place, n in enumerate(keep):  # a tent: 1 on its frame, 0 at the neighbouring keyframes
            copy.shape_key_add(name=f"frame {frames[n]}", from_mix=False).data.foreach_set("co", positions[n].ravel())
            around = [frames[keep[p]] for p in (place - 1, place, place + 1) if 0 <= p < len(keep)]
            weights[(f'key_blocks["frame {frames[n]}"].value', 0)] = (
                around,
                [1.0 if f == frames[n] else 0.0 for f in around],
            )
        animation.keyframe_values(copy.data.shape_keys, weights)
    return copy


def _decompose(matrix):
    from mathutils import Matrix

    location, rotation, scale = Matrix(matrix.tolist()).decompose()
    return tuple(location), tuple(rotation), tuple(scale)


def _exported_copies(scene, meshes, frames, matrices, keyframes):
    """(the .glb's bytes, {name: the .glb's node names of its copies}) of the meshes' copies
    (``_copy_for_export``; a shaped mesh's a copy per chunk of its kept frames, ``keyframes``),
    made in a scene of their own and removed afterwards: its frame changes drive nothing else."""
    export = bpy.data.scenes.new(f"{scene.name} web twin")
    export.frame_start, export.frame_end = scene.frame_start, scene.frame_end
    export.render.fps, export.render.fps_base = scene.render.fps, scene.render.fps_base
    collection = bpy.data.collections.new("QD Web Twin")
    export.collection.children.link(collection)
    copies = {}
    try:
        for obj in meshes:
            if obj.name not in keyframes:
                copies[obj.name] = [_copy_for_export(obj, collection, frames, matrices[obj.name])]
                continue
            shapes, keep = keyframes[obj.name]
            runs = chunks(keep)
            windows = [
                (frames[run[0]] if n else frames[0], frames[run[-1]] - (n + 1 < len(runs)))
                for n, run in enumerate(runs)
            ]
            copies[obj.name] = [
                _copy_for_export(obj, collection, frames, _shown(matrices[obj.name], frames, window), shapes, run)
                for run, window in zip(runs, windows)
            ]
        glb = _export_glb(export, [copy for parts in copies.values() for copy in parts])
        return glb, {name: [copy.name for copy in parts] for name, parts in copies.items()}
    finally:
        _remove(collection)
        bpy.data.scenes.remove(export)


def _export_glb(scene, copies):
    """The copies, the only objects of ``scene``, exported by Blender's glTF exporter, as .glb bytes."""
    import addon_utils

    if not addon_utils.check("io_scene_gltf2")[1]:  # Blender's own exporter, bundled but maybe off
        addon_utils.enable("io_scene_gltf2")
    view_layer = scene.view_layers[0]
    for obj in copies:
        obj.select_set(True, view_layer=view_layer)
    handle, path = tempfile.mkstemp(suffix=".glb")
    os.close(handle)
    try:
        with bpy.context.temp_override(scene=scene, view_layer=view_layer):
            bpy.ops.export_scene.gltf(
                filepath=path,
                export_format="GLB",
                use_selection=True,
                use_active_scene=True,
                export_cameras=False,
                export_lights=False,
                export_animations=True,
                export_animation_mode="SCENE",
                export_force_sampling=True,
                export_morph_normal=False,
                export_texcoords=False,
                export_extras=False,
                export_yup=True,
                export_apply=False,
            )
        return Path(path).read_bytes()
    finally:
        os.remove(path)


# --- the state, captions and camera ---------------------------------------------------------


def _stops(frames, moving):
    """Indices of the frames where a still stretch starts (a state reached), the first and the
    last; ``moving``: whether each frame differs from the one before."""
    starts = [n for n in range(1, len(frames)) if moving[n - 1] and not moving[n]] if len(frames) > 1 else []
    return sorted({0, *[n - 1 for n in starts], len(frames) - 1})


def held(frames, moving):
    """The held states: [first, last] frame of each still stretch (a state reached, or the
    first frame, and the frames that repeat it); ``moving``: whether each frame differs from the
    one before."""
    starts = [n for n in range(len(frames)) if n == 0 or (moving[n] and not (n + 1 < len(frames) and moving[n + 1]))]
    result = []
    for start in starts:
        end = start
        while end + 1 < len(frames) and not moving[end + 1]:
            end += 1
        if end > start or start == len(frames) - 1:
            result.append([frames[start], frames[end]])
    return result


def _camera_path(cameras):
    """The camera's place and turn each frame in the glTF's Y-up world ([x, y, z, qx, qy, qz,
    qw], as three.js takes them), or None when it never moves."""
    if len(cameras) < 2 or float(np.max(np.abs(cameras - cameras[0]))) <= 1e-6:
        return None
    from mathutils import Matrix

    turn = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])  # Z-up to Y-up: (x, y, z) to (x, z, -y)
    path = []
    for matrix in cameras:
        rotation = Matrix((turn @ matrix[:3, :3]).tolist()).to_quaternion()
        path.append([round(c, 6) for c in (*_y_up(matrix[:3, 3]), rotation.x, rotation.y, rotation.z, rotation.w)])
    return path


def belt_shape(belt):
    """What the pages need to draw a belt from its state w: its placement (world matrix), samples,
    size and its materials' names and viewport colours (front, back, edge)."""
    settings = belt.qd
    names = {"front": "QD Belt Front", "back": "QD Belt Back", "edge": "QD Dark"}
    defaults = {"front": [0.93, 0.42, 0.02], "back": [0.016, 0.15, 0.73], "edge": [0.05, 0.05, 0.05]}
    return {
        "matrix": np.array(belt.matrix_world, dtype=float).tolist(),
        "samples": int(settings.samples),
        "half_width": float(settings.half_width),
        "thickness": float(settings.thickness),
        "length": float(settings.length),
        "materials": names,
        "colours": {part: _material_colour(name, defaults[part]) for part, name in names.items()},
    }


def _take_over(belt, copies, pace):
    """What the page needs to take over the lesson's one demonstrator: the belt's shape, its
    demonstrator's settings, the pace of the moves the viewer keys, the belt's and the tag's nodes
    in the .glb (hidden and posed while the viewer holds the demonstrator)."""
    tag = lookup.tag_of(belt)
    if tag is None or tag.name not in copies or belt.name not in copies:
        return None
    settings = belt.qd
    return {
        "shape": belt_shape(belt),
        "settings": {
            "epsilon": float(settings.epsilon),
            "s_max": float(settings.s_max),
            "belt_trick": settings.belt_trick.lower(),
        },
        "pace": {field.name: getattr(pace, field.name) for field in dataclasses.fields(pace)},
        "belt_nodes": copies[belt.name],
        "tag_nodes": copies[tag.name],
    }


def fallback_cues(frames, fps, q, caption):
    """Cues for a scene keyed without a schedule: the caption while q moves, 'q = k' (the
    state's name, when it is one of ±1, ±i, ±j, ±k) while it is still. Frame f shows from
    (f - first)/fps, as in the movie; ``q``: the first belt's q each frame, or empty."""
    q = np.asarray(q, dtype=float).reshape(-1, 4)
    if len(q) != len(frames) or len(q) < 2:
        still = [False] * len(frames)  # no belt: the caption throughout
    else:
        differs = np.max(np.abs(np.diff(q, axis=0)), axis=1) > 1e-6  # frame n + 1 differs from frame n (q, not w:
        # a belt trick keeps q at -1 to within rounding while w slides)
        still = [not differs[0], *(not d for d in differs)]
    result, n = [], 0
    for is_still, run in itertools.groupby(still):
        length = len(list(run))
        name = captions.state_name(q[n]) if is_still else None
        text = f"q = {name}" if name else caption
        start = round((frames[n] - frames[0]) * 1000 / fps)
        end = round((frames[n + length - 1] + 1 - frames[0]) * 1000 / fps)
        n += length
        if not text:
            continue
        if result and result[-1].text == text and result[-1].end == start:
            result[-1] = captions.Cue(result[-1].start, end, text)
        else:
            result.append(captions.Cue(start, end, text))
    return result


def _y_up(vector):
    """Blender's Z-up world to glTF's Y-up (as the exporter converts)."""
    x, y, z = (float(c) for c in vector)
    return [x, z, -y]


def _camera(scene, matrices):
    camera = scene.camera
    world = camera.matrix_world
    forward = -np.array(world.col[2][:3], dtype=float)
    position = np.array(world.translation, dtype=float)
    centres = [m[:3, 3] for frames in matrices.values() for m in frames[:1]]
    depth = max(float(np.dot(np.mean(centres, axis=0) - position, forward)), 0.1) if centres else 1.0
    data = camera.data
    render = scene.render
    width, height = render.resolution_x * render.pixel_aspect_x, render.resolution_y * render.pixel_aspect_y
    fit = data.sensor_fit if data.sensor_fit != "AUTO" else ("HORIZONTAL" if width >= height else "VERTICAL")
    sensor = data.sensor_height if data.sensor_fit == "VERTICAL" else data.sensor_width
    return {
        "position": _y_up(position),
        "target": _y_up(position + depth * forward),
        "up": _y_up(np.array(world.col[1][:3])),
        "fov": math.degrees(2 * math.atan(sensor / (2 * data.lens))),
        "fit": fit,
        "aspect": width / height,
        "near": data.clip_start,
        "far": data.clip_end,
    }


def twin_parts(
    scene,
    caption="",
    cues=None,
    readout=None,
    frame_done=lambda: None,
    phase=lambda text: None,
    pace=None,
    subtitles=None,
    sound=None,
):
    """The .glb, state and WebVTT of a keyed scene (see the module docstring).

    ``cues``: the lesson's captions (``presentation.captions.cues``), else generated from the states
    and ``caption``; ``readout(w)``: the readout's text for a belt state w, as the movie prints
    it (default: ``typeset``'s readout as text, its angle as each belt's Readout Angles say; the
    page's typeset readout writes the lead belt's way); ``frame_done()``, called as each frame is
    sampled (for a progress line), and ``phase(text)`` as each of the other phases starts (the
    bounds, the export); ``pace``: the pace of the moves a viewer keys on taking over (default:
    the belt's, as the add-on keys); ``subtitles``: a narration's cues, ``sound``: its recording as MP3 bytes (``SOUND_TYPE``).
    ValueError, before any frame is set, for a scene too long to export (MAX_FRAMES, MAX_TARGETS
    and MAX_CHUNKS, MAX_GLB_BYTES)."""
    if scene.camera is None:
        raise ValueError("the scene has no camera: the twin's first view is the camera's")
    frames = list(range(scene.frame_start, scene.frame_end + 1))
    if len(frames) > MAX_FRAMES:
        raise ValueError(f"{len(frames)} frames: a web twin has at most {MAX_FRAMES}")
    meshes = _exported_meshes(scene)
    phase("checking the web twin's bounds")
    keyframes = _morph_keyframes(scene, meshes, frames)
    _check_size(meshes, frames, keyframes)
    belts = lookup.belts(scene)
    current = scene.frame_current
    try:
        matrices, geodesics, moving, cameras = _sample(
            scene, frames, meshes, [shapes for shapes, _ in keyframes.values()], belts, frame_done
        )
    finally:
        scene.frame_set(current)
    kept = {name: keep for name, (_, keep) in keyframes.items()}
    phase("exporting the web twin")
    glb, copies = _exported_copies(scene, meshes, frames, matrices, keyframes)
    texts = {  # held frames repeat a state
        belt.name: functools.lru_cache(maxsize=READOUTS_HELD)(readout or _readout_text(belt.qd.readout_angles))
        for belt in belts
    }
    states = {
        name: [{"w": list(w), "q": list(quat.exp_of_floats(w)), "readout": texts[name](w)} for w in ws]
        for name, ws in geodesics.items()
    }
    silhouette = [
        copy
        for belt in belts
        for obj in (belt, lookup.tag_of(belt))
        if obj is not None and obj.name in copies
        for copy in copies[obj.name]
    ]
    first_q = [s["q"] for s in states[belts[0].name]] if belts else []
    cue_list = (
        cues if cues is not None else fallback_cues(frames, scene.render.fps / scene.render.fps_base, first_q, caption)
    )
    if len(belts) == 1 and pace is None:
        pace = timeline.pace_of(belts[0], scene)
    state = {
        "readout_layout": readout_layout(),
        "readout_angles": belts[0].qd.readout_angles if belts else "radians",
        "resolution": [scene.render.resolution_x, scene.render.resolution_y],
        "axes": {axis: _material_colour(f"QD Axis {axis}", (0.5, 0.5, 0.5)) for axis in "ijk"},
        "inset": _inset(belts[0], copies) if len(belts) == 1 else None,
        "frame_start": frames[0],
        "frame_end": frames[-1],
        "fps": scene.render.fps / scene.render.fps_base,
        "camera": _camera(scene, matrices),
        "belts": [belt.name for belt in belts],
        "states": states,
        "stops": [frames[n] for n in _stops(frames, moving)],
        "holds": held(frames, moving),
        "camera_path": _camera_path(cameras),
        "live": _take_over(belts[0], copies, pace) if len(belts) == 1 else None,
        "ball": ball_of(ball_look(scene, belts[0]), first_q) if len(belts) == 1 else None,
        "sound": None
        if sound is None
        else {"type": SOUND_TYPE, "bytes": len(sound), "sha256": hashlib.sha256(sound).hexdigest()},
        "caption": caption,
        "silhouette": silhouette,
        "morphing": [copy for name in keyframes for copy in copies[name]],
        "targets": {copy: len(run) for name, keep in kept.items() for copy, run in zip(copies[name], chunks(keep))},
        "keyframes": {
            copy: [frames[n] for n in run]
            for name, keep in kept.items()
            for copy, run in zip(copies[name], chunks(keep))
        },
        "nodes": {copy: name for name, parts in copies.items() for copy in parts},
    }
    narration = None if subtitles is None else captions.webvtt(subtitles)
    return Parts(glb, state, captions.webvtt(cue_list), narration, sound)


def _readout_text(angles):
    """A belt state's readout as text (``typeset.text_of``), its exponent's angle in ``angles``."""
    return lambda w: typeset.text_of(typeset.readout(w, angles=angles))


def readout_layout():
    """The typeset texts' metrics, for the pages' port of ``typeset`` (the readout, the captions):
    each glyph's advance in ems ("style character" keys), the scripts' scale, raise and lowering,
    the line spacing, a caption's em and margins as shares of the frame."""
    return {
        "advances": {f"{style} {character}": width for (character, style), width in typeset.ADVANCES.items()},
        "script_scale": typeset.SCRIPT_SCALE,
        "script_raise": typeset.SCRIPT_RAISE,
        "line_spacing": typeset.LINE_SPACING,
        "script_lower": typeset.SCRIPT_LOWER,
        "caption_height": typeset.CAPTION_HEIGHT,
        "caption_margin": typeset.CAPTION_MARGIN,
    }


def ball_look(scene, belt):
    """How the pages draw the rotation ball of ``belt`` beside it, as the movies' inset does
    (``pipeline.ball_inset``), or None when no ball in ``scene`` follows it: ``view``, the
    picture's right, up and the direction towards the eye from the ball's own eyepoint, in the
    ball's i, j, k (``eyepoint.view_axes``); ``colours``, linear RGB of the path, the jumps' dots,
    the marker, the outline, the shell, the i-k circle and each axis; ``labels``, the text hues of
    i, j and k (the readout's, darkened for text, where the scene has them)."""
    if ball_display.find(scene, belt) is None:
        return None
    axes = {axis: _material_colour(f"QD Axis {axis}", materials.AXIS_COLOURS[axis][:3]) for axis in "ijk"}
    parts = {
        "path": ball_display.PATH_COLOUR,
        "jump": ball_display.JUMP_COLOUR,
        "marker": ball_display.MARKER_COLOUR,
        "outline": ball_display.OUTLINE_COLOUR,
        "shell": ball_display.SHELL_COLOUR,
        "circle": ball_display.CIRCLE_COLOUR,
    }
    return {
        "view": [list(row) for row in eyepoint.view_axes(eyepoint.BALL_ELEVATION, eyepoint.BALL_AZIMUTH)],
        "colours": {**{name: list(colour[:3]) for name, colour in parts.items()}, **axes},
        "shell_opacity": ball_display.SHELL_COLOUR[3],
        "labels": {axis: _material_colour(f"QD Text {axis}", axes[axis]) for axis in "ijk"},
    }


def ball_of(look, q):
    """The lesson page's ball (``look``, ``ball_look``'s, or None): with the ball's path of the
    tag's rotations ``q`` a frame (``core.rotation_ball.path``): each frame's ``points`` (axis
    times angle), the frame indices of its ``crossings`` (the jump to the antipode comes between
    the frame before and that one) and their ``exits`` through the surface."""
    if look is None:
        return None
    found = rotation_ball.path(q)

    def rounded(points):
        return [[round(float(c), 7) for c in point] for point in points]

    return {
        **look,
        "points": rounded(found.points),
        "crossings": found.crossings.tolist(),
        "exits": rounded(found.exits),
    }


def _material_colour(name, default):
    """A material's viewport colour (linear RGB), else ``default``."""
    material = bpy.data.materials.get(name)
    return list(material.diffuse_color[:3]) if material is not None else list(default)


def _inset(belt, copies):
    """What the page's inset needs (the movies' tag inset, qd_addon/pipeline/inset.py): the
    tag's nodes, the view from above the demonstrator (right i, up -k, towards the viewer j, in
    the glTF's Y-up world) and the inset's side, five belt half widths."""
    tag = lookup.tag_of(belt)
    if tag is None or tag.name not in copies:
        return None
    axes = np.array(belt.matrix_world, dtype=float)[:3, :3]
    return {
        "nodes": copies[tag.name],
        "right": _y_up(axes[:, 0]),
        "up": _y_up(-axes[:, 2]),
        "toward": _y_up(axes[:, 1]),
        "span": 5.0 * belt.qd.half_width,
        "backdrop": _material_colour("QD Inset", (0.6, 0.62, 0.66)),
    }


def _remove(collection):
    """Remove the copies, their meshes and their actions (by name: removing one frees others)."""
    actions = set()
    for obj in list(collection.objects):
        keys = obj.data.shape_keys
        for owner in (obj, keys):
            if owner is not None and owner.animation_data and owner.animation_data.action:
                actions.add(owner.animation_data.action.name)
        data = obj.data
        bpy.data.objects.remove(obj)
        if data.users == 0:
            bpy.data.meshes.remove(data)
    for name in actions:
        action = bpy.data.actions.get(name)
        if action is not None and action.users == 0:
            bpy.data.actions.remove(action)
    bpy.data.collections.remove(collection)


# --- the page -------------------------------------------------------------------------------


def _module_url(source):
    return "data:text/javascript;base64," + base64.b64encode(source.encode()).decode()


def _three_sources():
    sources = {name: _vendored(path).decode("utf-8") for name, (path, _) in THREE_MODULES.items()}
    # a data: URL has no base for relative imports: name the one GLTFLoader makes
    sources["three/addons/loaders/GLTFLoader.js"] = sources["three/addons/loaders/GLTFLoader.js"].replace(
        "'../utils/BufferGeometryUtils.js'", "'three/addons/utils/BufferGeometryUtils.js'"
    )
    return sources


def page_modules():
    """The pages' own modules (PAGE_MODULES) as data: URLs, for an import map."""
    return {name: _module_url((PAGE_ASSETS / file).read_text(encoding="utf-8")) for name, file in PAGE_MODULES.items()}


def _script_text(text):
    """Text safe inside a <script> element."""
    return text.replace("</", "<\\/")


def script_json(value):
    """``value`` as JSON that reads the same inside a <script> element: < > & written as \\u
    escapes, so that no "</script>" or "<!--" can end or swallow the element."""
    text = json.dumps(value, separators=(",", ":"))
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def html_text(text):
    """``text`` as an HTML element's text: & and < as character references."""
    return text.replace("&", "&amp;").replace("<", "&lt;")


def page(parts, title):
    """The twin's HTML: the page's assets, three.js and the parts, inlined."""
    problem = three_problem()
    if problem:
        raise ValueError(problem)
    imports = {"imports": {name: _module_url(source) for name, source in _three_sources().items()}}
    imports["imports"].update(page_modules())
    template = (PAGE_ASSETS / "twin.html").read_text(encoding="utf-8")
    fills = {
        "TITLE": html_text(title),
        "STYLE": (PAGE_ASSETS / "twin.css").read_text(encoding="utf-8"),
        "IMPORTMAP": script_json(imports),
        "STATE": script_json(parts.state),
        "KEYS": (PAGE_ASSETS / "keys.html").read_text(encoding="utf-8"),
        "CAPTIONS": _script_text(parts.vtt),
        "SUBTITLES": _script_text(parts.subtitles or ""),
        "SOUND": base64.b64encode(parts.sound).decode() if parts.sound else "",
        "GLB": base64.b64encode(gzip.compress(parts.glb, compresslevel=9, mtime=0)).decode(),
        "SCRIPT": _script_text((PAGE_ASSETS / "twin.js").read_text(encoding="utf-8")),
    }
    return re.sub(r"<!--QD:([A-Z]+)-->", lambda match: fills[match.group(1)], template)


def _element(html, name):
    match = re.search(rf'<script type="[^"]*" id="qd-{name}">(.*?)</script>', html, re.S)
    if match is None:
        raise ValueError(f"the page has no qd-{name} element")
    return match.group(1).replace("<\\/", "</")


def read_glb(data):
    """(JSON chunk, binary chunk) of a .glb; ValueError if it is not one."""
    if len(data) < 28 or data[:4] != b"glTF":
        raise ValueError("not a binary glTF")
    _, version, length = struct.unpack_from("<4sII", data)
    json_length, json_type = struct.unpack_from("<II", data, 12)
    if version != 2 or length != len(data) or json_type != 0x4E4F534A:
        raise ValueError("a damaged binary glTF")
    document = json.loads(data[20 : 20 + json_length])
    binary = data[28 + json_length :]
    return document, binary


def read_page(html):
    """(glTF JSON, glb binary, state, WebVTT text) of a written twin."""
    glb = gzip.decompress(base64.b64decode(_element(html, "glb")))
    document, binary = read_glb(glb)
    return document, binary, json.loads(_element(html, "state")), _element(html, "captions")


def read_narration(html):
    """(the narration's WebVTT text or None, its sound's bytes or None) of a written page."""
    subtitles, sound = _element(html, "subtitles"), _element(html, "sound").strip()
    return subtitles or None, base64.b64decode(sound, validate=True) if sound else None


def verify(path, frame_count):
    """Decode a written twin and check its frame counts; ValueError naming the path and what is wrong."""
    try:
        return check_page(Path(path).read_text(encoding="utf-8"), frame_count)
    except ValueError as error:
        raise ValueError(f"{path}: {error}") from None


def check_page(html, frame_count):
    """Decode a twin's HTML and check its frame counts; its state, or ValueError saying what is wrong."""
    document, _, state, vtt = read_page(html)
    frames = state["frame_end"] - state["frame_start"] + 1
    if frames != frame_count or any(len(s) != frame_count for s in state["states"].values()):
        raise ValueError(f"the state has {frames} frames, expected {frame_count}")
    accessors = document["accessors"]
    times = [
        accessors[sampler["input"]]["count"] for anim in document.get("animations", ()) for sampler in anim["samplers"]
    ]
    if any(count not in (1, 2, frame_count) for count in times):
        raise ValueError(f"an animation has {sorted(set(times))} keys, expected {frame_count}")
    targets = {mesh["name"]: len(mesh["primitives"][0].get("targets", ())) for mesh in document["meshes"]}
    for node in state["morphing"]:
        mesh = document["meshes"][next(n["mesh"] for n in document["nodes"] if n["name"] == node)]
        if len(mesh["primitives"][0].get("targets", ())) != state["targets"][node]:
            raise ValueError(f"{node} has {targets} morph targets, expected {state['targets'][node]}")
    captions.parse_subtitles(vtt)
    subtitles, sound = read_narration(html)
    if subtitles is not None:
        captions.parse_subtitles(subtitles)
    expected = state.get("sound")
    if (sound is None) != (expected is None) or (
        sound is not None
        and (len(sound) != expected["bytes"] or hashlib.sha256(sound).hexdigest() != expected["sha256"])
    ):
        raise ValueError("the page's sound does not read back as written")
    return state


def check_targets(path):
    """Before any work, for the twin ``path`` and its captions beside it: ValueError for a name
    Windows cannot hold or a path past the system's limit, ``safe_write.NotOurs`` for something
    there that is not a file, ``safe_write.OutputInUse`` for a file another program holds open
    (Windows)."""
    path = Path(path)
    vtt_path = captions_path(path)
    if vtt_path.parent.exists() and not vtt_path.parent.is_dir():
        raise safe_write.NotOurs(
            f"{vtt_path.parent} is not a folder for the captions: move it away or choose another path"
        )
    for target in (path, vtt_path):
        safe_write.check_names(target)
        safe_write.check_lengths(target)
        safe_write.check_in_the_way(target)


def write(scene, path, title, **options):
    """Write the twin of ``scene`` to ``path`` (.html) and its captions (``captions_path``:
    captions/x.vtt, where no player loads them by itself for a movie of the same name; the
    narration's cues when there are ``subtitles``, as beside a movie, else the captions) through
    ``safe_write``: each under a temporary name beside it, read back and checked (the sound too,
    byte for byte), then both renamed into place together (a failure, or a signal, leaves both
    previous files as they were and no temporary behind). Returns the paths. ValueError for a
    scene too long to export or three.js damaged, and as ``check_targets`` (nothing is written
    then); ``safe_write.WriteFailed`` naming the path and the cause. ``options``: ``twin_parts``'s
    (caption, cues, readout, frame_done, phase, pace, subtitles, sound)."""
    path = Path(path)
    vtt_path = captions_path(path)
    problem = three_problem()
    if problem:
        raise ValueError(problem)
    check_targets(path)
    folder = vtt_path.parent
    parts = twin_parts(scene, **options)
    html = page(parts, title)
    made = [each for each in (folder, *folder.parents) if not each.exists()]
    folder.mkdir(parents=True, exist_ok=True)
    try:
        _write_both(path, html, vtt_path, parts.subtitles or parts.vtt, scene.frame_end - scene.frame_start + 1)
    except BaseException:
        for empty in made:  # the folders made for them, left as they were
            with contextlib.suppress(OSError):
                empty.rmdir()
        raise
    return [path, vtt_path]


def _write_both(path, html, vtt_path, vtt, frame_count):
    """The page and its captions, each written, read back and checked, renamed together."""
    with safe_write.together():
        with safe_write.writing(path) as partial:
            partial.write_text(html, encoding="utf-8", newline="\n")
            try:
                check_page(partial.read_text(encoding="utf-8"), frame_count)
            except ValueError as error:
                raise safe_write.Damaged(str(error)) from None
            safe_write.replace(partial, path)
        with safe_write.writing(vtt_path) as partial:
            partial.write_text(vtt, encoding="utf-8", newline="\n")
            if captions.parse_subtitles(partial.read_text(encoding="utf-8")) != captions.parse_subtitles(vtt):
                raise safe_write.Damaged("the captions do not read back as written")
            safe_write.replace(partial, vtt_path)
