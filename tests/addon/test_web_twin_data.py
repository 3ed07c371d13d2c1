"""A twin's data is Blender's own: the belt's morph targets, decoded from the .glb the export
writes, are the belt's evaluated vertices at their frames, and the tag's node animation its
evaluated place."""

import bpy
import numpy as np

from qd_addon.exports import web_twin
from tests.addon.helpers import evaluated_vertices

WIDTHS = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}
INDICES = {5121: "<u1", 5123: "<u2", 5125: "<u4"}


def _floats(document, binary, view_index, offset, count):
    view = document["bufferViews"][view_index]
    return np.frombuffer(binary, "<f4", count, view.get("byteOffset", 0) + offset)


def accessor(document, binary, index):
    """A float accessor's values (count, width), dense or sparse, decoded here."""
    found = document["accessors"][index]
    assert found["componentType"] == 5126
    count, width = found["count"], WIDTHS[found["type"]]
    values = np.zeros((count, width), dtype=np.float32)
    if "bufferView" in found:
        values[:] = _floats(document, binary, found["bufferView"], found.get("byteOffset", 0), count * width).reshape(
            count, width
        )
    sparse = found.get("sparse")
    if sparse:
        indices, changed = sparse["indices"], sparse["values"]
        view = document["bufferViews"][indices["bufferView"]]
        at = np.frombuffer(
            binary,
            INDICES[indices["componentType"]],
            sparse["count"],
            view.get("byteOffset", 0) + indices.get("byteOffset", 0),
        )
        values[at] = _floats(
            document, binary, changed["bufferView"], changed.get("byteOffset", 0), sparse["count"] * width
        ).reshape(-1, width)
    return values


def y_up(points):
    """Blender's Z-up (x, y, z) as glTF's Y-up (x, z, -y), as the exporter converts."""
    points = np.asarray(points)
    return np.stack([points[:, 0], points[:, 2], -points[:, 1]], axis=1)


def farthest_from(points, reference):
    """The largest distance from any of ``points`` to the nearest of ``reference``."""
    return float(np.sqrt(((points[:, None, :] - reference[None, :, :]) ** 2).sum(axis=2).min(axis=1).max()))


def test_the_morph_targets_and_the_tags_path_are_blenders_evaluated_data(empty_scene, tmp_path):
    assert bpy.ops.qd.add_demonstrator() == {"FINISHED"}
    belt = bpy.context.active_object
    assert bpy.ops.qd.run_program(program="i j") == {"FINISHED"}
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    empty_scene.collection.objects.link(camera)
    camera.location, camera.rotation_euler = (0.0, -4.0, 0.5), (1.5, 0.0, 0.0)
    empty_scene.camera = camera
    out = tmp_path / "twin.html"
    scenes = list(bpy.data.scenes)
    assert bpy.ops.qd.export_web_twin(filepath=str(out)) == {"FINISHED"}
    assert list(bpy.data.scenes) == scenes  # the copies' own scene is gone
    document, binary, state, _ = web_twin.read_page(out.read_text(encoding="utf-8"))
    nodes = {node["name"]: node for node in document["nodes"]}
    targets = [
        (copy, target, frame)
        for copy, name in state["nodes"].items()
        if name == belt.name
        for target, frame in enumerate(state["keyframes"][copy])
    ]
    assert len(targets) == sum(state["targets"][copy] for copy in state["morphing"]) > 6
    for copy, target, frame in targets[:: len(targets) // 6]:  # some from the start to the end
        primitives = document["meshes"][nodes[copy]["mesh"]]["primitives"]
        empty_scene.frame_set(frame)
        blender = y_up(evaluated_vertices(belt))
        drawn = np.vstack(
            [
                accessor(document, binary, primitive["attributes"]["POSITION"])
                + accessor(document, binary, primitive["targets"][target]["POSITION"])
                for primitive in primitives
            ]
        )
        assert farthest_from(drawn, blender) < 1e-5 and farthest_from(blender, drawn) < 1e-5, frame
    tag = belt.qd.tag
    tag_node = document["nodes"].index(nodes[state["inset"]["nodes"][0]])
    animation, channel = next(
        (animation, channel)
        for animation in document["animations"]
        for channel in animation["channels"]
        if channel["target"] == {"node": tag_node, "path": "translation"}
    )
    sampler = animation["samplers"][channel["sampler"]]
    times = accessor(document, binary, sampler["input"])[:, 0]
    places = accessor(document, binary, sampler["output"])
    fps = empty_scene.render.fps / empty_scene.render.fps_base
    for frame in (1, 17, empty_scene.frame_end):
        empty_scene.frame_set(frame)
        at = int(np.argmin(np.abs(times - frame / fps)))  # the exporter writes frame f at time f / fps
        assert np.allclose(places[at], y_up([tag.matrix_world.translation])[0], atol=1e-5), frame


def test_a_viewport_rotation_ball_is_drawn_by_the_page_not_exported(empty_scene, tmp_path):
    """With the Rotation Ball shown, the export carries the ball's path a frame (the marker's point
    at each frame, as Blender evaluates it) for the page to draw, and none of the ball's meshes,
    whose path Geometry Nodes reveal by the frame (a glTF would hold it at one frame)."""

    from qd_addon.kinds import ball_display

    assert bpy.ops.qd.add_demonstrator() == {"FINISHED"}
    belt = bpy.context.active_object
    assert bpy.ops.qd.run_program(program="k k") == {"FINISHED"}
    assert bpy.ops.qd.rotation_ball() == {"FINISHED"}
    ball = ball_display.find(empty_scene, belt)
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    empty_scene.collection.objects.link(camera)
    camera.location, camera.rotation_euler = (0.0, -4.0, 0.5), (1.5, 0.0, 0.0)
    empty_scene.camera = camera
    out = tmp_path / "twin.html"
    assert bpy.ops.qd.export_web_twin(filepath=str(out)) == {"FINISHED"}
    document, _, state, _ = web_twin.read_page(out.read_text(encoding="utf-8"))
    parts = {obj.name for obj in ball.children_recursive}
    assert parts and not parts & set(state["nodes"].values())  # the exported copies, by the names they were copied from
    assert len(state["ball"]["crossings"]) == 1
    _, marker = ball_display.parts(ball)
    for n, frame in list(enumerate(range(state["frame_start"], state["frame_end"] + 1)))[::7]:
        empty_scene.frame_set(frame)
        point = ball.matrix_world.inverted() @ marker.matrix_world.translation
        np.testing.assert_allclose(
            state["ball"]["points"][n], np.array(point) * np.pi / ball_display.RADIUS, atol=2e-5, err_msg=str(frame)
        )
