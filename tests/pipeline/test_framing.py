"""Framing, measured: every preset, every 4th frame, each object's evaluated vertices projected
through Blender's own camera matrix lie inside the frame with a margin, and the texts (captions,
readouts) and the tag insets overlap no object and no other overlay; on the same frames, with the
camera fixed, the demonstrators are big in the frame. With the camera fixed, at every frame at
1280x720, each tag stays at least 24 px from every readout; and each axis label faces the camera
and is clear of every arrow."""

import math

import bpy
import numpy as np
import pytest
from mathutils import Matrix, Vector

from qd_addon.blender import lookup
from qd_addon.core import quat
from qd_addon.core.belt import as_belt_state
from qd_addon.kinds import demonstrator_rig
from qd_addon.pipeline import holds, readout_glyphs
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
    """A caption, a readout, a deformation's values, a tag inset or the frame's legend: drawn over
    the scene, in the camera's view."""
    obj = scene.objects.get(name)
    return obj is None or any(
        key in obj for key in ("qd_caption", "qd_belt", "qd_value", "qd_legend")
    )  # None: an inset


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
TAG_CLEARANCE = 24  # pixels between a tag and a readout at 1280x720


def tag_points(belt, tag, w):
    """The tag's mesh where the add-on draws it for the belt state w (``demonstrator_rig.draw``):
    at the ribbon's free end, the centre of its last corners, turned by e^w; world points."""
    vertices = demonstrator_rig.ribbon_of(belt.qd).vertices(w)
    free_end = 0.5 * (vertices[-4] + vertices[-1])
    local = np.array([vertex.co for vertex in tag.data.vertices]) @ quat.to_matrix(quat.exp(w)).T + free_end
    matrix = np.array(belt.matrix_world) @ np.array(tag.matrix_parent_inverse)
    return local @ matrix[:3, :3].T + matrix[:3, 3]


def pixel_gap(a, b, size):
    """The distance in pixels between two frame boxes (0 where they overlap)."""
    dx = max(0.0, b[0] - a[2], a[0] - b[2]) * size[0]
    dy = max(0.0, b[1] - a[3], a[1] - b[3]) * size[1]
    return float(np.hypot(dx, dy))


def tags_near_readouts(scene, drawn):
    """(pixels, frame, tag, readout) where a tag comes nearest to a readout, over every frame of
    the scene, the camera fixed: each readout's box the union of its boxes on ``drawn``'s frames
    (it changes only in its second line's length), each tag's box at every frame from its belt's
    keyed state, placed as the add-on draws it (``tag_points``) and checked against Blender's
    evaluated boxes on ``drawn``'s frames."""
    transform, size = camera_transform(scene), (scene.render.resolution_x, scene.render.resolution_y)
    readouts = [obj.name for obj in scene.objects if obj.get("qd_belt") is not None]
    union = {name: np.array([boxes[name] for boxes in drawn.values()]) for name in readouts}
    union = {name: (*found[:, :2].min(axis=0), *found[:, 2:].max(axis=0)) for name, found in union.items()}
    nearest = (math.inf, None, None, None)
    for _, belt in readout_glyphs.readouts(scene):
        tag = lookup.tag_of(belt)
        for frame in range(scene.frame_start, scene.frame_end + 1):
            box = frame_box(transform, tag_points(belt, tag, as_belt_state(readout_glyphs.geodesic_at(belt, frame))))
            if frame in drawn:
                np.testing.assert_allclose(box, drawn[frame][tag.name], atol=0.5 / size[1], err_msg=str(frame))
            for name, readout in union.items():
                nearest = min(nearest, (pixel_gap(box, readout, size), frame, tag.name, name))
    return nearest


def axis_label_faults(scene):
    """Each axis label ("QD Axis Label i"... of a stand's or a Dirac rig's mesh) that the camera
    sees at a slant (its face turned more than 26 degrees from the camera) or that an arrow's
    projected vertex enters (its box in the frame widened by 2 pixels): [(object, label, what)]."""
    transform, size = camera_transform(scene), np.array([scene.render.resolution_x, scene.render.resolution_y])
    camera = np.array(scene.camera.matrix_world.translation)
    faults = []
    for obj in scene.objects:
        groups = {g.index: g.name[-1] for g in obj.vertex_groups if g.name.startswith("QD Axis Label ")}
        if not groups or obj.hide_render:
            continue
        matrix = np.array(obj.matrix_world)
        world = np.array([vertex.co for vertex in obj.data.vertices]) @ matrix[:3, :3].T + matrix[:3, 3]
        members = {
            name: [v.index for v in obj.data.vertices if any(e.group == g for e in v.groups)]
            for g, name in groups.items()
        }
        axis_slots = [
            n
            for n, slot in enumerate(obj.material_slots)
            if slot.material and slot.material.name.startswith("QD Axis ")
        ]
        arrowed = {i for polygon in obj.data.polygons if polygon.material_index in axis_slots for i in polygon.vertices}
        arrows = world[sorted(arrowed - {i for indices in members.values() for i in indices})]
        for name, indices in members.items():
            label = world[indices]
            centre = label.mean(axis=0)
            normal = np.linalg.svd(label - centre)[2][-1]  # the flat label's plane
            towards = (camera - centre) / np.linalg.norm(camera - centre)
            if abs(normal @ towards) < 0.9:
                faults.append(
                    (obj.name, name, f"seen at a slant: {math.degrees(math.acos(abs(normal @ towards))):.0f} degrees")
                )
            box = np.array(frame_box(transform, label)) * np.tile(size, 2) + [-2, -2, 2, 2]
            clip = transform[:, :3] @ arrows.T + transform[:, 3:]
            pixels = 0.5 * (clip[:2] / clip[3] + 1.0) * size[:, None]
            inside = (pixels[0] > box[0]) & (pixels[0] < box[2]) & (pixels[1] > box[1]) & (pixels[1] < box[3])
            if inside.any():
                faults.append((obj.name, name, f"{int(inside.sum())} arrow vertices in its box"))
    return faults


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
    if camera == "fixed":
        if preset in SIZE_OF:
            SIZE_OF[preset](built, drawn)
        assert (built.render.resolution_x, built.render.resolution_y) == (1280, 720)
        nearest = tags_near_readouts(built, drawn)
        assert nearest[0] >= TAG_CLEARANCE, nearest
        assert axis_label_faults(built) == []


def test_the_size_measure_sees_a_distant_camera():
    built, _, _ = scene_module.build_scene(scene_module.SceneOptions(program="i", resolution=(640, 360)))
    near = demonstrator_sizes(built, boxes_at(built, [1, built.frame_end]))
    built.camera.data.lens *= 0.5
    far = demonstrator_sizes(built, boxes_at(built, [1, built.frame_end]))
    assert far == pytest.approx((0.5 * near[0], 0.5 * near[1]), rel=0.05)


def test_the_label_measure_sees_a_label_edge_on_and_one_on_its_arrow():
    built, _, _ = scene_module.build_scene(scene_module.SceneOptions(program="i", resolution=(640, 360)))
    assert axis_label_faults(built) == []
    (stand,) = [obj for obj in built.objects if obj.vertex_groups.get("QD Axis Label j")]
    mesh, group = stand.data, stand.vertex_groups["QD Axis Label j"].index
    label = [vertex.index for vertex in mesh.vertices if any(element.group == group for element in vertex.groups)]
    slot = next(n for n, slot in enumerate(stand.material_slots) if slot.material.name == "QD Axis j")
    arrow = sorted(
        {i for polygon in mesh.polygons if polygon.material_index == slot for i in polygon.vertices} - set(label)
    )
    positions = np.array([vertex.co for vertex in mesh.vertices])
    centre = positions[label].mean(axis=0)
    view = (stand.matrix_world.inverted() @ built.camera.matrix_world).to_3x3()
    turned = np.array(Matrix.Rotation(math.radians(80), 3, view.col[1].normalized()))  # about the view's up

    def moved(new):
        changed = positions.copy()
        changed[label] = new
        mesh.vertices.foreach_set("co", changed.astype(np.float32).ravel())
        mesh.update()
        return axis_label_faults(built)

    assert [fault[1:2] for fault in moved(centre + (positions[label] - centre) @ turned.T)] == [("j",)]  # edge-on
    on_its_arrow = moved(positions[arrow].mean(axis=0) + positions[label] - centre)  # facing, over its arrow
    assert [fault[1] for fault in on_its_arrow] == ["j"] and "arrow vertices" in on_its_arrow[0][2]


def test_the_gap_measure_sees_a_tag_brought_to_the_readout():
    built, _, _ = scene_module.build_scene(scene_module.SceneOptions(program="ijk"))
    drawn = boxes_at(built, sampled_frames(built))
    pixels, frame, _, readout = tags_near_readouts(built, drawn)
    assert pixels >= TAG_CLEARANCE
    built.objects[readout].location.y += 0.02  # the readout raised towards the tag, in the camera's view
    lowered = boxes_at(built, sampled_frames(built))
    assert tags_near_readouts(built, lowered)[0] < pixels - 10
