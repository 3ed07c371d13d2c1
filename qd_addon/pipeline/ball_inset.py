"""The rotation ball beside the belt (--rotation-ball): the lead demonstrator's ball pinned to the
camera's view, labelled and typeset as the readout and the captions are.

The ball is the add-on's own (``kinds.ball_display``: the see-through ball of radius pi, the path
of the tag's rotations so far with its jumps to the antipode dotted in orange, a dark marker at
the tag's rotation), hung from the camera as the tag inset is (``inset``), so it stays in its
place in the picture, in front of the scene. It is seen from an eyepoint of its own (``turn``:
``eyepoint.BALL_ELEVATION``, ``BALL_AZIMUTH``), where its i, j and k axes stand apart in the
picture; from the movie's camera k would point nearly down along j. Its labels are typeset glyph texts (``glyphs``)
pinned beside the ends of its axes, the bold i, j and k in their axes' hues; under it a line
counts the jumps so far, one glyph text a count, keyed visible over the frames it holds (the
count changes on the frame the path's jump appears). Only the shell's far half is kept, so that
it shades the ball behind the path without dimming it, and a thin dark circle outlines the ball.
Every part is marked ``qd_inset`` with the inset's name (the framing tests take it as one
overlay). Blender draws all of it by itself in every engine, and a baked file needs nothing more
than the ball's marker keyed (``bake``).
"""

from dataclasses import replace

import bmesh
import bpy
import numpy as np
from mathutils import Matrix, Vector

from ..blender import animation, materials, meshes, objects, roles
from ..kinds import ball_display
from ..presentation import eyepoint, typeset
from . import glyphs, viewpoint

HEIGHT = 0.34  # the ball's diameter, of the frame's height: 245 px at 1280x720
LABEL_HEIGHT, COUNT_HEIGHT = 0.05, 0.042  # ems, of the frame's height
LABEL_REACH = 1.25  # the labels stand beyond the axes' ends, in their length in the picture
LABEL_CLEARANCE = 0.3  # and their boxes at least this far outside the outline, in ems
LABEL_HALF_HEIGHT = 0.42  # half the height of i, j and k's box about their middle, ems
OUTLINE_PIXELS = 2.0
DISTANCE, LABEL_DISTANCE = 1.5, 1.2  # from the camera: in front of the scene, the labels in front of the ball
MARGIN = 0.03  # of the frame's width, to its right edge


def name_of(belt):
    """The inset's name, which its parts carry as ``qd_inset``."""
    return f"{belt.name} Rotation Ball"


# A preset's look with room for the ball at the right (``beside``): the camera moved this share of
# the frame's width to the right and this much farther back.
BESIDE_SHIFT, BESIDE_PULL_BACK = 0.09, 1.12


def beside(look, shift=BESIDE_SHIFT, pull_back=BESIDE_PULL_BACK):
    """``look`` (a ``viewpoint.Look``) moved to make room for the ball: the camera and its target
    ``shift`` of the frame's width (at the target) to the right, so the scene stands further left,
    and ``pull_back`` times farther, so it still fits. A preset fitted with the ball
    (``Preset.rotation_ball``) keeps its own look."""
    elevation, azimuth = look.elevation, look.azimuth
    towards = eyepoint.direction(elevation, azimuth)
    right = Vector((towards[2], 0.0, -towards[0])).normalized()  # j x towards: the picture's right
    sensor = bpy.types.Camera.bl_rna.properties["sensor_width"].default  # the movies' camera keeps Blender's
    width = look.distance * sensor / look.lens
    target = Vector(look.target) + shift * width * right
    return replace(look, target=tuple(target), distance=pull_back * look.distance)


def check_one_demonstrator(preset_name, belts):
    """ValueError unless the preset shows one demonstrator: the ball follows one tag, at the right
    of a frame that the demonstrator shares with nothing else."""
    if len(belts) != 1:
        shows = "no demonstrator" if not belts else f"{len(belts)} demonstrators side by side"
        raise ValueError(
            f"--rotation-ball: the {preset_name} preset shows {shows}; the rotation ball follows the tag "
            f"of one (a program, or a preset of one demonstrator)"
        )


def place(scene, height=HEIGHT, margin=MARGIN, y=0.56):
    """Where the ball's centre goes, (x, y) of the frame (0..1 from the bottom left): at the right,
    its labels ``margin`` inside the frame's edge, above the tag inset and below the captions."""
    render = scene.render
    half_width = 0.5 * LABEL_REACH * height * render.resolution_y / render.resolution_x
    label = 0.5 * LABEL_HEIGHT * render.resolution_y / render.resolution_x
    return 1 - margin - half_width - label, y


def count_text(jumps):
    return f"{jumps} jump" if jumps == 1 else f"{jumps} jumps"


def add(scene, camera, belt, material, at=None, height=HEIGHT):
    """The rotation ball of ``belt`` pinned at ``at`` (the frame's (x, y); default ``place``),
    ``height`` of the frame's height across, with its labels and its count of jumps in
    ``material`` (the readout's); the ball's root."""
    x, y = place(scene, height) if at is None else at
    with bpy.context.temp_override(scene=scene, collection=scene.collection):
        ball = ball_display.add_ball(bpy.context, belt, (0.0, 0.0, 0.0), labels=False)
    viewpoint.pin_to_view(ball, scene, camera, x, y, height, em=2 * ball_display.RADIUS, distance=DISTANCE)
    ball.matrix_basis = ball.matrix_basis @ turn(ball.matrix_basis.translation).to_4x4()
    _far_half_only(ball)
    outline = _outline(scene, camera, ball)
    bpy.context.view_layer.update()
    texts = _labels(scene, camera, ball, outline, material) + _counts(
        scene, camera, belt, material, x, y - 0.5 * height
    )
    for obj in (*ball.children_recursive, ball, outline, *texts):
        obj["qd_inset"] = name_of(belt)
        obj.visible_shadow = False  # Cycles and EEVEE: none of the ball on the scene, nor the scene's on it
        obj.display.show_shadows = False
    return ball


def turn(centre):
    """The ball's rotation in the camera's frame, the ball's centre at ``centre`` (camera
    coordinates): seen from its own eyepoint (``eyepoint.BALL_ELEVATION``, ``BALL_AZIMUTH``, in the
    ball's i, j, k, which are the paper's) along the ray from the camera to its centre, the paper's j up."""
    # rows: the view's right, up, towards the eye
    paper_to_view = Matrix(eyepoint.view_axes(eyepoint.BALL_ELEVATION, eyepoint.BALL_AZIMUTH))
    ray = -centre.normalized()  # from the centre towards the camera
    above = (Vector((0.0, 1.0, 0.0)) - ray.y * ray).normalized()
    return Matrix((above.cross(ray), above, ray)).transposed() @ paper_to_view


def _far_half_only(ball):
    """The ball's shell cut to its half away from the camera: behind the path, the marker and the
    dots, it shades the ball without dimming them (the near half is seen through, over all of them)."""
    shell = next(child for child in ball.children if child.name.startswith("Ball Shell"))
    towards = (ball.matrix_basis.inverted().to_3x3() @ -ball.matrix_basis.translation).normalized()
    mesh = shell.data.copy()
    editing = bmesh.new()
    editing.from_mesh(mesh)
    near = [face for face in editing.faces if face.calc_center_median().dot(towards) > 0.0]
    bmesh.ops.delete(editing, geom=near, context="FACES")
    editing.to_mesh(mesh)
    editing.free()
    old, shell.data = shell.data, mesh
    if old.users == 0:
        bpy.data.meshes.remove(old)


def _outline(scene, camera, ball, segments=96):
    """The ball's outline: a thin circle about its centre, square to the ray from the camera,
    hung from the camera (the silhouette of the see-through sphere is faint on the backdrop)."""
    centre = ball.matrix_basis.translation
    radius = ball_display.RADIUS * ball.matrix_basis.to_scale()[0] * 1.003
    ray = -centre.normalized()
    above = (Vector((0.0, 1.0, 0.0)) - ray.y * ray).normalized()
    right = above.cross(ray)
    angles = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    points = np.array(centre) + radius * (
        np.cos(angles)[:, None] * np.array(right) + np.sin(angles)[:, None] * np.array(above)
    )
    pixel = 2 * viewpoint.view_half_height(scene, camera, centre.length) / scene.render.resolution_y
    mesh = meshes.tube(bpy.data.meshes.new("QD Ball Outline"), points, OUTLINE_PIXELS / 2 * pixel, closed=True)
    mesh.materials.append(materials.flat("QD Ball Outline", ball_display.OUTLINE_COLOUR))
    return objects.link(scene.collection, "QD Ball Outline", mesh, camera, roles.NONE)


def _text(scene, camera, name, text, material, x, y, height):
    """A glyph text of ``text`` centred on x, its baseline at y, pinned to the camera's view."""
    obj = glyphs.make_text(name, typeset.layout(text, "center"), material)
    scene.collection.objects.link(obj)
    viewpoint.pin_to_view(obj, scene, camera, x, y, height, distance=LABEL_DISTANCE)
    return obj


# Half an x-height (0.55 em in DejaVu Sans): from a label's baseline to the middle of i, j and k.
LABEL_MIDDLE = 0.28


def _labels(scene, camera, ball, outline, material):
    """i, j and k beyond the ends of their axes as the camera sees them: along each axis's
    direction in the picture, LABEL_REACH times its length there or, where the axis is
    foreshortened, their boxes clear of the ``outline`` (as the camera projects it) by
    LABEL_CLEARANCE ems."""
    aspect = scene.render.resolution_x / scene.render.resolution_y

    def seen(world):  # in frame heights from the frame's bottom left
        x, y = viewpoint.frame_position(scene, camera, world)
        return Vector((x * aspect, y))

    centre = seen(ball.matrix_world.translation)
    rim = [seen(outline.matrix_world @ vertex.co) - centre for vertex in outline.data.vertices]
    labels = []
    for axis, direction in zip("ijk", ((1, 0, 0), (0, 1, 0), (0, 0, 1))):
        towards = seen(ball.matrix_world @ (ball_display.RADIUS * Vector(direction))) - centre
        along = towards.normalized()
        half = (0.5 * typeset.width(typeset.layout(axis)), LABEL_HALF_HEIGHT)  # the label's half box, ems
        extent = LABEL_HEIGHT * (half[0] * abs(along.x) + half[1] * abs(along.y))
        clear = max(point.dot(along) for point in rim) + LABEL_CLEARANCE * LABEL_HEIGHT + extent
        at = centre + along * max(LABEL_REACH * towards.length, clear)
        x, y = at.x / aspect, at.y - LABEL_MIDDLE * LABEL_HEIGHT
        labels.append(_text(scene, camera, f"QD Ball Label {axis}", axis, material, x, y, LABEL_HEIGHT))
    return labels


def _counts(scene, camera, belt, material, x, bottom):
    """The count of jumps so far under the ball, a text a count, each shown from the frame of its
    jump (the first from the start) up to the next's."""
    frames, found = ball_display.ball_path(belt)
    jumps = [] if frames is None else [int(frames[n]) for n in found.crossings]
    every = list(range(scene.frame_start, scene.frame_end + 1))
    starts = [scene.frame_start, *jumps, scene.frame_end + 1]
    texts = []
    for count, (start, end) in enumerate(zip(starts, starts[1:])):
        obj = _text(
            scene,
            camera,
            f"QD Ball Count {count}",
            count_text(count),
            material,
            x,
            bottom - 1.2 * COUNT_HEIGHT,
            COUNT_HEIGHT,
        )
        obj["qd_ball_jumps"] = count
        animation.key_shown(obj, set(range(start, end)), every)
        texts.append(obj)
    return texts
