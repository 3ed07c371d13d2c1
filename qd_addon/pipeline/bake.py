"""Baking a demonstrator scene so that stock Blender renders it with no add-on installed.

The add-on rebuilds belts, Dirac belts and quaternion paths every frame; a render farm's
Blender has no add-on. Baking replaces that with data Blender animates by itself: one shape
key a distinct shape for each driven mesh or curve (its value keyed 1 over the frames that show
it and 0 elsewhere, with constant interpolation), keyed transforms for tags, inner objects and
markers, and one readout object per distinct text, shown only on its frames. Only the frames
that show something new (``holds.distinct_frames``) are evaluated: a hold keeps its frame's
shape, transforms and text. Each kind of driven object says what to bake (``bake_targets``);
the baked objects stop being driven (their role cleared), so a Blender that does have the
add-on renders the same baked frames.
"""

import numpy as np

from .. import handlers
from ..blender import animation, roles
from . import glyphs, readout_glyphs
from .holds import distinct_frames


def _positions(obj):
    """Vertex (mesh) or point (curve) positions, flat float32."""
    if obj.type == "MESH":
        positions = np.empty(3 * len(obj.data.vertices), dtype=np.float32)
        obj.data.attributes["position"].data.foreach_get("vector", positions)
        return positions
    points = obj.data.splines[0].points
    coordinates = np.empty(4 * len(points), dtype=np.float32)
    points.foreach_get("co", coordinates)
    return np.ascontiguousarray(coordinates.reshape(-1, 4)[:, :3]).ravel()


def _shape_keys(obj, runs, last_frame):
    """One shape key a run of ``runs`` [(first frame, positions)], its value keyed 1 from its
    first frame to the next run's (or ``last_frame``) and 0 elsewhere (constant)."""
    obj.shape_key_add(name="Basis", from_mix=False).interpolation = "KEY_LINEAR"
    for frame, run_positions in runs:
        obj.shape_key_add(name=f"frame {frame}", from_mix=False).data.foreach_set("co", run_positions)
    keys = obj.data.shape_keys
    starts = [frame for frame, _ in runs]
    for start, end in zip(starts, [*starts[1:], last_frame + 1]):
        zeros = [f for f in (starts[0], start - 1, end) if f != start and starts[0] <= f <= last_frame]
        animation.key_constant(
            keys, f'key_blocks["frame {start}"].value', sorted({start: 1.0, **dict.fromkeys(zeros, 0.0)}.items())
        )


def _copy_text(readout, text, mesh, n):
    """A still copy of a readout showing ``text``, whose glyphs ``mesh`` holds (a copy of the
    readout's mesh while it showed the text)."""
    copy = readout.copy()
    copy.data = mesh
    copy[glyphs.TEXT_PROPERTY] = text
    copy.name = f"{readout.name} {n}"
    for key in ("qd_belt", "qd_lines"):
        del copy[key]
    for collection in readout.users_collection:
        collection.objects.link(copy)
    return copy


def bake_scene(scene):
    """Bake everything the add-on drives over the scene's frame range (see the module docstring)."""
    frames = list(range(scene.frame_start, scene.frame_end + 1))
    current = scene.frame_current
    found = handlers.driven(scene)
    driven = [obj for kind in handlers.KINDS for obj in found[kind.ROLE]]
    shaped, moved = [], []
    for kind in handlers.KINDS:
        for obj in found[kind.ROLE]:
            shapes, transforms = kind.bake_targets(obj)
            shaped += shapes
            moved += transforms
    readouts = [display for display, _ in readout_glyphs.readouts(scene)]
    shapes, matrices = {o.name: [] for o in shaped}, {o.name: [] for o in moved}
    texts = {r.name: {} for r in readouts}  # readout: {text: (a copy of its mesh, frames shown)}
    shown_now = {}
    for frame, new in zip(frames, distinct_frames(scene, frames)):
        if new:
            scene.frame_set(frame)
            for obj in shaped:  # a caption changing over a still belt leaves its shape as it was
                positions, runs = _positions(obj), shapes[obj.name]
                if not runs or not np.array_equal(runs[-1][1], positions):
                    runs.append((frame, positions))
            for obj in moved:
                matrices[obj.name].append((frame, obj.matrix_basis.copy()))
            shown_now = {display.name: glyphs.text_of(display) for display in readouts}
        # A new text's mesh is copied now and its object made after the loop: an object linked
        # here would make every later frame change rebuild the depsgraph's relations.
        for display in readouts:
            seen, text = texts[display.name], shown_now[display.name]
            if text not in seen:
                seen[text] = (display.data.copy(), set())
            seen[text][1].add(frame)
    for obj in shaped:
        _shape_keys(obj, shapes[obj.name], frames[-1])
    for obj in moved:
        animation.key_transforms(obj, *zip(*matrices[obj.name]))
    for display in readouts:
        for n, (text, (mesh, shown)) in enumerate(texts[display.name].items()):
            animation.key_shown(_copy_text(display, text, mesh, n), shown, frames)
        display.hide_render = display.hide_viewport = True
    for obj in driven:
        obj.qd.role = roles.NONE  # the handlers and the readouts leave the baked objects alone
    scene.frame_set(current)
