"""The belt's frame along its spine (figure 8): the tangent t, binormal b and normal n as arrows.

Shown when the belt's ``obj.qd.show_frame`` is on: a child mesh of the belt (role BELT_FRAME)
with three arrows at each of STATIONS samples evenly along the spine, each arrow in the colour
of the axis it starts as at the fixed end (section 4.2: t0 = k, b0 = i, n0 = j), standing on
the belt's top face. The frame is R(gamma(s)) applied to (t0, b0, n0) (``core.belt.frames``),
read off the belt's own vertices; the demonstrator's refresh rewrites the arrows' vertices with
the belt's, one write a frame.
"""

from functools import lru_cache

import bpy
import numpy as np

from . import materials, meshes, objects, roles

ROLE = roles.BELT_FRAME
ROLES = (  # the roles of its objects: (identifier, name, description, the number files store), for obj.qd.role
    (
        roles.BELT_FRAME,
        "Belt Frame",
        "The belt's frame (tangent, binormal, normal) drawn along its spine (figure 8)",
        12,
    ),
)
STATIONS = 5
ARROW_LENGTH = 0.19  # in belt lengths: the stations are 1/4 apart, a few large arrows read best
# Each arrow's axis, the axis it starts as, and its local frame: (x, y, z) -> the frame vectors
# (index into (t, b, n)) with z along the arrow; cyclic in the right-handed (b, n, t).
ARROWS = (("t", "k", (1, 2, 0)), ("b", "i", (2, 0, 1)), ("n", "j", (0, 1, 2)))


@lru_cache(maxsize=1)
def arrow_template():
    """A unit arrow along +z (``meshes.arrow``): its vertices (v, 3) and faces, as arrays."""
    mesh = meshes.arrow(bpy.data.meshes.new("QD Frame Arrow"), 1.0, 0.06, 0.3, 0.15, segments=8)
    vertices = np.array([tuple(v.co) for v in mesh.vertices], dtype=np.float32)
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


@lru_cache(maxsize=8)
def stations(samples):
    """The sample indices the arrows stand at: STATIONS evenly from the fixed end to the tag."""
    at = np.round(np.linspace(0, samples - 1, STATIONS)).astype(int)
    at.setflags(write=False)
    return at


def arrow_vertices(ribbon_vertices, samples, length):
    """The arrows' vertices (3 * STATIONS * v, 3), float32, for the belt's vertices: at each
    station the arrows t, b, n in order, from the middle of the top face.

    The frame is read off the ribbon's corners (``presentation.topology.ribbon_faces``: corner 0 is
    +b +n, 1 is -b +n, 2 is +b -n), so the arrows show the frame of the belt as drawn, at a
    fraction of the cost of computing it again; t = b x n.
    """
    template, _ = arrow_template()
    corners = ribbon_vertices.reshape(samples, 4, 3)[stations(samples)]
    b, n = corners[:, 0] - corners[:, 1], corners[:, 0] - corners[:, 2]
    b /= np.sqrt(np.einsum("ij,ij->i", b, b))[:, None]
    n /= np.sqrt(np.einsum("ij,ij->i", n, n))[:, None]
    t = b[:, [1, 2, 0]] * n[:, [2, 0, 1]] - b[:, [2, 0, 1]] * n[:, [1, 2, 0]]  # b x n (np.cross costs more)
    frame = np.stack([t, b, n], axis=1)  # (stations, t b n, 3)
    base = 0.5 * (corners[:, 0] + corners[:, 1])
    placed = base[:, None, None] + (ARROW_LENGTH * length) * (template @ frame[:, _ORDERS])
    return placed.reshape(-1, 3)


_ORDERS = np.array([order for _, _, order in ARROWS])
