"""Framing, measured: every preset, every 4th frame, each object's evaluated vertices projected
through Blender's own camera matrix lie inside the frame with a margin, and the texts (captions,
readouts) and the tag insets overlap no object and no other overlay; on the same frames, with the
camera fixed, the demonstrators are big in the frame."""

import bpy
import numpy as np
import pytest
from mathutils import Vector

from qd_addon.blender import lookup
from qd_addon.pipeline import holds
from qd_addon.pipeline import scene as scene_module
from qd_addon.pipeline.presets import PRESETS

MARGIN = 0.02  # of the frame's width and height
FRAME_STEP = 4


def camera_transform(scene):
    """The 4x4 map from world points to clip space of the scene's camera at this frame."""
    render, camera = scene.render, scene.camera.evaluated_get(bpy.context.evaluated_depsgraph_get())
    projection = camera.calc_matrix_camera(
        bpy.context.evaluated_depsgraph_get(), x=render.resolution_x, y=render.resolution_y
    )
    return np.array(projection) @ np.array(camera.matrix_world.inverted())


def frame_box(transform, points):
    """The (x0, y0, x1, y1) box of world ``points`` in the frame, 0..1 from the bottom left."""
    clip = transform[:, :3] @ points.T + transform[:, 3:]  # a point a column: the reductions run along rows
    assert (clip[3] > 0).all(), "a point behind the camera"
    xy = 0.5 * (clip[:2] / clip[3] + 1.0)
    return (*xy.min(axis=1), *xy.max(axis=1))


def evaluated_vertices(evaluated):
    """The local vertices of an evaluated object: a mesh's evaluated data (its modifiers applied),
    a curve's or a text's through ``to_mesh``."""
    mesh = evaluated.data if evaluated.type == "MESH" else evaluated.to_mesh()
    local = np.empty((len(mesh.vertices), 3), dtype=np.float32)  # Blender's own type: read as one copy
    mesh.vertices.foreach_get("co", local.ravel())
    if evaluated.type != "MESH":
        evaluated.to_mesh_clear()
    return local.astype(np.float64)


def rendered_boxes(scene, glyph_corners):
    """{object name: frame box} of every mesh, curve and glyph text drawn at this frame: meshes by
    their evaluated vertices, instanced glyphs by their bounding boxes; lights and the floor left
    out. ``glyph_corners``: {glyph object: its bounding box's corners}, filled as they are met (a
    glyph's mesh is made once per file and never changes: a text changes by its points)."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    transform = camera_transform(scene)
    points, glyphs = {}, {}
    for instance in depsgraph.object_instances:
        owner = (instance.parent if instance.is_instance else instance.object).original
        if owner.type not in {"MESH", "CURVE", "FONT"} or owner.name == "QD Floor" or owner.hide_render:
            continue
        name = f"QD Inset {owner['qd_inset']}" if "qd_inset" in owner else owner.name  # an inset is one thing
        matrix = np.array(instance.matrix_world)
        if instance.is_instance:
            glyph = instance.object.name
            if glyph not in glyph_corners:
                glyph_corners[glyph] = np.array(instance.object.bound_box)
            glyphs.setdefault(name, []).append((matrix, glyph_corners[glyph]))
        else:
            local = evaluated_vertices(instance.object)
            points.setdefault(name, []).append(local @ matrix[:3, :3].T + matrix[:3, 3])
    for name, placed in glyphs.items():  # a text's glyphs at once
        matrices, corners = (np.array(column) for column in zip(*placed))
        world = np.einsum("kij,kpj->kpi", matrices[:, :3, :3], corners) + matrices[:, None, :3, 3]
        points.setdefault(name, []).append(world.reshape(-1, 3))
    return {name: frame_box(transform, np.concatenate(parts)) for name, parts in points.items() if sum(map(len, parts))}


def boxes_at(scene, frames):
    """{frame: ``rendered_boxes``} at each of ``frames`` (ascending), the scene evaluated only
    where it shows something new: a frame at which every F-curve has the value it had at the
    frame before shows what that frame showed (``holds.distinct_frames``, held against the
    evaluated scene in ``tests/pipeline/test_holds.py``), so a frame with no new frame since the
    previous of ``frames`` has its boxes."""
    every = list(range(frames[0], frames[-1] + 1))
    new = dict(zip(every, holds.distinct_frames(scene, every)))
    glyph_corners, drawn = {}, {}
    for previous, frame in zip([frames[0] - 1, *frames], frames):
        if any(new[between] for between in range(previous + 1, frame + 1)):
            scene.frame_set(frame)
            boxes = rendered_boxes(scene, glyph_corners)
        drawn[frame] = boxes
    return drawn


def is_overlay(scene, name):
    """A caption, a readout, a tag inset or the frame's legend: drawn over the scene, in the camera's view."""
    obj = scene.objects.get(name)
    return obj is None or any(key in obj for key in ("qd_caption", "qd_belt", "qd_legend"))  # None: an inset's name


def overlap(a, b):
    return min(a[2], b[2]) > max(a[0], b[0]) and min(a[3], b[3]) > max(a[1], b[1])


def framing_faults(scene, drawn):
    """Every fault in ``drawn`` (``boxes_at``): (frame, what, the names) for a box within MARGIN
    of the frame's edge or an overlay over another object's box."""
    faults = []
    for frame, boxes in drawn.items():
        for name, box in boxes.items():
            if min(box[0], box[1], 1 - box[2], 1 - box[3]) < MARGIN:
                faults.append((frame, "near the edge", name, tuple(round(v, 3) for v in box)))
        overlays = [name for name in boxes if is_overlay(scene, name)]
        for name in overlays:
            for other in boxes:
                if other != name and (other not in overlays or other < name) and overlap(boxes[name], boxes[other]):
                    faults.append((frame, "overlaps", name, other))
    return faults


def sampled_frames(scene):
    return sorted({*range(scene.frame_start, scene.frame_end + 1, FRAME_STEP), scene.frame_end})


def test_the_measure_sees_an_object_pushed_out_of_the_frame_and_a_caption_over_the_belt():
    built, _, _ = scene_module.build_scene(scene_module.SceneOptions(program="i"))
    assert not framing_faults(built, boxes_at(built, [1]))
    belt = next(obj for obj in built.objects if obj.get("qd_belt") is not None)["qd_belt"]
    caption = next(obj for obj in built.objects if "qd_caption" in obj)
    middle = sum((vertex.co for vertex in belt.data.vertices), Vector()) / len(belt.data.vertices)
    caption.matrix_world.translation = belt.matrix_world @ middle  # on the belt's middle
    faults = framing_faults(built, boxes_at(built, [1]))
    assert any(fault[1] == "overlaps" and caption.name in fault[2:] for fault in faults)
    belt.parent.location.x += 3.0
    assert any(
        fault[1] == "near the edge" and fault[2] == "QD Belt" for fault in framing_faults(built, boxes_at(built, [1]))
    )


DIRAC_PARTS = {"DIRAC_BELTS", "DIRAC_INNER", "DIRAC_OUTER"}


def demonstrators(scene):
    """The names of each demonstrator's parts: a belt and its tag, or a Dirac rig's belts, inner
    shape and hollow ball (its axes left out, as a demonstrator's are)."""
    meshes = [obj for obj in scene.objects if obj.type == "MESH"]
    belts = [{obj.name, lookup.tag_of(obj).name} for obj in meshes if obj.qd.role == "BELT"]
    dirac = {obj.name for obj in meshes if obj.qd.role in DIRAC_PARTS}
    return belts + ([dirac] if dirac else [])


def demonstrator_boxes(scene, drawn):
    """[[the (x0, y0, x1, y1) box of a demonstrator's parts at each frame of ``drawn``] for each
    demonstrator], x in frame heights from the left (issue 21 measures sizes in the frame's
    height: a side across the frame counts as much as one up it), y 0..1 from the bottom: the
    boxes of their evaluated vertices projected by the camera (``boxes_at``)."""
    parts = demonstrators(scene)
    aspect = scene.render.resolution_x / scene.render.resolution_y
    boxes = [[] for _ in parts]
    for frame_boxes in drawn.values():
        for names, track in zip(parts, boxes):
            box = np.array([frame_boxes[name] for name in names])
            track.append((aspect * box[:, 0].min(), box[:, 1].min(), aspect * box[:, 2].max(), box[:, 3].max()))
    return [np.array(track) for track in boxes]


def larger_side(boxes):
    return np.maximum(boxes[..., 2] - boxes[..., 0], boxes[..., 3] - boxes[..., 1])


def swept_box(boxes):
    return np.array([*boxes[:, :2].min(axis=0), *boxes[:, 2:].max(axis=0)])


def demonstrator_sizes(scene, drawn):
    """(the median over the frames of ``drawn`` of the demonstrator's larger side, the larger side
    of the box it sweeps over all of them), in frame heights (``demonstrator_boxes``)."""
    (boxes,) = demonstrator_boxes(scene, drawn)
    return float(np.median(larger_side(boxes))), float(larger_side(swept_box(boxes)))


SINGLE = sorted(
    name
    for name, preset in PRESETS.items()
    if preset.build.__name__
    in {"build_program", "build_solid", "build_beside_its_path", "build_with_frame", "build_dirac"}
)
SEVERAL = sorted(name for name, preset in PRESETS.items() if preset.build.__name__ in {"_fig1", "_fig2"})


def is_big(scene, drawn):
    """The belt and tag (or a Dirac rig): at a typical frame (the median) their larger side at
    least 35 % of the frame's height, over the whole animation they span at least 60 % of it
    (issue 21)."""
    median, swept = demonstrator_sizes(scene, drawn)
    assert median >= 0.35 and swept >= 0.6, (median, swept)


def use_the_frames_width(scene, drawn):
    """Figures 1 and 2, side by side: over the animation the demonstrators span at least 75 % of
    the frame's width, and each one's larger side is typically (the median) at least a quarter
    of its height."""
    each = demonstrator_boxes(scene, drawn)
    union = swept_box(np.concatenate(each))
    medians = [float(np.median(larger_side(boxes))) for boxes in each]
    width = (union[2] - union[0]) * scene.render.resolution_y / scene.render.resolution_x
    assert len(each) > 1 and width >= 0.75 and min(medians) >= 0.25, (width, medians)


SIZE_OF = {**dict.fromkeys(SINGLE, is_big), **dict.fromkeys(SEVERAL, use_the_frames_width)}


@pytest.mark.parametrize("camera", ["fixed", "orbit"])
@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_every_object_is_inside_the_frame_uncovered_and_the_demonstrators_big(preset, camera):
    """At every 4th frame no object near the frame's edge and no overlay over an object or
    another overlay; with the fixed camera, on the same frames, the demonstrators' size
    (``is_big`` for one, ``use_the_frames_width`` for several side by side)."""
    built, _, _ = scene_module.build_scene(scene_module.SceneOptions(program=preset, camera=camera))
    drawn = boxes_at(built, sampled_frames(built))
    faults = framing_faults(built, drawn)
    assert not faults, f"{len(faults)} faults, the first: {faults[:4]}"
    if camera == "fixed" and preset in SIZE_OF:
        SIZE_OF[preset](built, drawn)


def test_the_size_measure_sees_a_distant_camera():
    built, _, _ = scene_module.build_scene(scene_module.SceneOptions(program="i", resolution=(640, 360)))
    near = demonstrator_sizes(built, boxes_at(built, [1, built.frame_end]))
    built.camera.data.lens *= 0.5
    far = demonstrator_sizes(built, boxes_at(built, [1, built.frame_end]))
    assert far == pytest.approx((0.5 * near[0], 0.5 * near[1]), rel=0.05)
