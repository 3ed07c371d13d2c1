"""Which frames show something new, found from the F-curves (``holds.distinct_frames``), against
the scene evaluated frame by frame; and the bake, which keys one shape a hold."""

import hashlib

import bpy
import numpy as np
import pytest

from qd_addon.pipeline import bake, glyphs, holds
from qd_addon.pipeline import scene as scene_module
from qd_addon.pipeline.presets import PRESETS


def evaluated_signature(scene):
    """A digest of what a render of the current, evaluated frame depends on that changes from
    frame to frame: every object's transform and visibility, every mesh's and curve's points and
    the texts' characters (the reference for ``holds.distinct_frames``)."""
    digest = hashlib.blake2b(digest_size=16)
    for obj in scene.objects:
        digest.update(obj.name.encode() + bytes([obj.hide_render]))
        digest.update(np.array(obj.matrix_world, dtype=np.float32).tobytes())
        if obj.type == "MESH":
            points = np.empty(3 * len(obj.data.vertices), dtype=np.float32)
            obj.data.attributes["position"].data.foreach_get("vector", points)
            digest.update(points.tobytes())
        elif obj.type == "CURVE":
            for spline in obj.data.splines:
                points = np.empty(4 * len(spline.points), dtype=np.float32)
                spline.points.foreach_get("co", points)
                digest.update(points.tobytes())
        digest.update(str(obj.get("qd_text", "")).encode())
    return digest.digest()


# One preset of each way of building a scene (presets.py), the orbiting camera and the belt's frame.
EVERY_BUILD = ["fig1", "fig2", "hold-k", "tetrahedron", "belt-trick", "fig7", "follow", "fig8"]


@pytest.mark.parametrize(
    "preset, options",
    [(name, {}) for name in EVERY_BUILD] + [("ijk", {"camera": "orbit"}), ("i j", {"show_frame": True})],
)
def test_the_frames_found_distinct_are_those_the_evaluated_scene_shows_changed(preset, options):
    """``distinct_frames`` reads the F-curves only; the scene evaluated frame by frame (the
    handlers drawing every belt, path and readout) changes at exactly those frames: between
    holds, and at every frame while the camera orbits."""
    assert {PRESETS[name].build.__name__ for name in EVERY_BUILD} == {
        preset.build.__name__ for preset in PRESETS.values()
    }
    built, _, _ = scene_module.build_scene(
        scene_module.SceneOptions(program=preset, resolution=(64, 36), fps=2, **options)
    )
    frames = list(range(built.frame_start, built.frame_end + 1))
    signatures = []
    for frame in frames:
        built.frame_set(frame)
        signatures.append(evaluated_signature(built))
    changed = [n == 0 or signatures[n] != signatures[n - 1] for n in range(len(frames))]
    assert holds.distinct_frames(built, frames) == changed
    assert (sum(changed) == len(frames)) == (options.get("camera") == "orbit")


def evaluated_state(belt, tag):
    """The belt's evaluated vertices (shape keys applied) and the tag's world matrix."""
    evaluated = belt.evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = evaluated.to_mesh()
    points = np.empty(3 * len(mesh.vertices), dtype=np.float32)
    mesh.vertices.foreach_get("co", points)
    evaluated.to_mesh_clear()
    return points, np.array(tag.matrix_world)


def glyph_points(text_object):
    """What a text's mesh holds: each glyph's index and place."""
    mesh = text_object.data
    return [
        (value.value, tuple(vertex.co))
        for value, vertex in zip(mesh.attributes[glyphs.GLYPH_ATTRIBUTE].data, mesh.vertices)
    ]


def test_the_bake_keys_one_shape_a_hold_and_shows_every_frame_as_the_add_on_drew_it_readout_included():
    built, _, animated = scene_module.build_scene(
        scene_module.SceneOptions(program="i j", resolution=(64, 36), fps=2, axes=False)
    )
    (belt,) = animated.belts
    tag = belt.qd.tag
    (readout,) = [obj for obj in built.objects if obj.get("qd_belt") == belt]
    frames = list(range(built.frame_start, built.frame_end + 1))
    drawn = []
    for frame in frames:
        built.frame_set(frame)
        drawn.append((*evaluated_state(belt, tag), glyphs.text_of(readout), glyph_points(readout)))
    shapes = 1 + sum(n > 0 and not np.array_equal(drawn[n][0], drawn[n - 1][0]) for n in range(len(frames)))
    assert shapes < len(frames) / 2  # the lesson holds each state
    bake.bake_scene(built)
    assert belt.qd.role == "NONE" and len(belt.data.shape_keys.key_blocks) == 1 + shapes
    copies = [obj for obj in built.objects if obj.name.startswith(f"{readout.name} ")]
    assert len(copies) == len({text for *_, text, _ in drawn})  # a still copy a text
    for frame, (points, matrix, text, places) in zip(frames[::-1], drawn[::-1]):
        built.frame_set(frame)
        baked_points, baked_matrix = evaluated_state(belt, tag)
        np.testing.assert_allclose(baked_points, points, atol=1e-6, err_msg=f"frame {frame}")
        np.testing.assert_allclose(baked_matrix, matrix, atol=1e-6, err_msg=f"frame {frame}")
        (shown,) = [
            copy for copy in copies if not copy.evaluated_get(bpy.context.evaluated_depsgraph_get()).hide_render
        ]
        assert glyphs.text_of(shown) == text and glyph_points(shown) == places, frame
