"""The belt's frame along its spine (figure 8): the tangent t, binormal b and normal n as arrows.

Shown when the belt's ``obj.qd.show_frame`` is on: a child mesh of the belt (role BELT_FRAME)
with three arrows at each of STATIONS samples evenly along the spine, each arrow in the colour
of the axis it starts as at the fixed end (section 4.2: t0 = k, b0 = i, n0 = j), standing on
the belt's top face. The frame is R(gamma(s)) applied to (t0, b0, n0) (``core.belt.frames``);
the demonstrator's refresh rewrites the arrows' vertices with the belt's, one write a frame.
"""

from functools import lru_cache

import bpy
import numpy as np

from . import materials, meshes, objects
from .core import belt as core_belt

ROLE = "BELT_FRAME"
STATIONS = 9
ARROW_LENGTH = 0.1  # in belt lengths: the stations are 1/8 apart
# Each arrow's axis, the axis it starts as, and its local frame: (x, y, z) -> the frame vectors
# (index into (t, b, n)) with z along the arrow; cyclic in the right-handed (b, n, t).
ARROWS = (("t", "k", (1, 2, 0)), ("b", "i", (2, 0, 1)), ("n", "j", (0, 1, 2)))


@lru_cache(maxsize=1)
def arrow_template():
    """A unit arrow along +z (``meshes.arrow``): its vertices (v, 3) and faces, as arrays."""
    mesh = meshes.arrow(bpy.data.meshes.new("QD Frame Arrow"), 1.0, 0.05, 0.32, 0.13, segments=8)
    vertices = np.array([tuple(v.co) for v in mesh.vertices])
    faces = [tuple(p.vertices) for p in mesh.polygons]
    bpy.data.meshes.remove(mesh)
    return vertices, faces


def find(belt):
    """The belt's frame object, or None."""
    return next((child for child in belt.children if child.qd.role == ROLE), None)


def build(belt):
    """Make the frame object if ``show_frame`` is on and it is missing; remove it if off."""
    shown = find(belt)
    if not belt.qd.show_frame:
        if shown is not None:
            mesh = shown.data
            bpy.data.objects.remove(shown)
            if mesh.users == 0:
                bpy.data.meshes.remove(mesh)
        return
    if shown is not None:
        return
    vertices, faces = arrow_template()
    mesh = bpy.data.meshes.new("QD Belt Frame")
    count = len(vertices)
    all_faces = [tuple(index + count * arrow for index in face) for arrow in range(3 * STATIONS) for face in faces]
    mesh.from_pydata(np.zeros((3 * STATIONS * count, 3)).tolist(), [], all_faces)
    for _, axis, _ in ARROWS:
        mesh.materials.append(materials.material(f"QD Axis {axis}", materials.AXIS_COLOURS[axis]))
    mesh.polygons.foreach_set("material_index", np.repeat(np.tile(np.arange(3), STATIONS), len(faces)))
    mesh.update()
    objects.link(belt.users_collection[0], "QD Belt Frame", mesh, belt, ROLE)


def stations(samples):
    """The sample indices the arrows stand at: STATIONS evenly from the fixed end to the tag."""
    return np.round(np.linspace(0, samples - 1, STATIONS)).astype(int)


def arrow_vertices(w, ribbon_vertices, samples, length, half_thickness):
    """The arrows' vertices (3 * STATIONS * v, 3) for a belt state, float32: at each station, the
    arrows t, b, n in order, from the top face's middle (the spine lifted along n)."""
    template, _ = arrow_template()
    at = stations(samples)
    frame = np.stack([vectors[at] for vectors in core_belt.frames(w, samples)], axis=1)  # (stations, 3: t b n, 3)
    spine = ribbon_vertices.reshape(samples, 4, 3).mean(axis=1)[at]
    base = spine + half_thickness * frame[:, 2]
    axes = np.stack([frame[:, list(order)] for _, _, order in ARROWS], axis=1)  # (stations, 3 arrows, xyz, 3)
    placed = base[:, None, None] + ARROW_LENGTH * length * np.einsum("vc,sacd->savd", template, axes)
    return placed.reshape(-1, 3).astype(np.float32)


def refresh(belt, w, ribbon_vertices, samples):
    """Move the arrows to the state ``w`` (the belt's vertices already computed for it)."""
    shown = find(belt)
    if shown is None or shown.mode == "EDIT":
        return
    settings = belt.qd
    meshes.write_positions(shown.data, arrow_vertices(w, ribbon_vertices, samples, settings.length,
                                                      0.5 * settings.thickness))
