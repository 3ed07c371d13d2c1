"""Quaternion paths in the viewport (figures 4, 6 and 7): a curve on the S^2 slice of S^3.

A paths display draws the unit quaternions of its source on a translucent sphere, the slice
of S^3 whose j part is zero: a belt's geodesic from 1 to q (figure 7, right), or the
quaternions a Dirac rig's deformation applies shell by shell (figures 4 and 6). A marker
follows the path's end: the tag's q, or the inner sphere's rotation. The root is turned like
a demonstrator's stand, so the slice (``core.paths``, in the demonstrator's frame) shows i to
the right and k towards the viewer as the demonstrator's axes do, with 1 at the top where
the demonstrator has j; the poles 1 and -1, i and k are labelled, and the great circle of the
pure quaternions (i-k) is drawn. A kind of driven object (see ``handlers``): ``refresh``
keeps it current every frame.
"""

import math

import bpy
import numpy as np
from mathutils import Matrix

from ..blender import animation, lookup, materials, meshes, objects, roles
from ..core import belt as core_belt
from ..core import paths
from . import dirac_rig

ROLE = roles.PATHS
ROLES = (  # the roles of its objects: (identifier, name, description, the number files store), for obj.qd.role
    (roles.PATHS, "Quaternion Paths", "A display of quaternion paths on the S^2 slice of S^3", 9),
    (roles.PATHS_CURVE, "Paths Curve", "The path of a quaternion paths display", 10),
    (roles.PATHS_MARKER, "Paths Marker", "The marker at the end of a displayed path", 11),
)
STAMPED = False
RADIUS = 0.5
SAMPLES = 129


def path_of(source, frame=None):
    """The quaternions of a belt's geodesic or of a rig's deformation, shape (SAMPLES, 4)."""
    if source.qd.role == dirac_rig.ROLE:
        settings = source.qd_dirac
        mode, s, t = (
            (settings.mode, settings.s, settings.t) if frame is None else dirac_rig.parameters_at(source, frame)
        )
        if mode == "trick":
            return paths.belt_trick_path(t, SAMPLES)
        return paths.unfurling_path(2.0 * t - 1.0 if mode == "spin" else s, t, SAMPLES)
    w = source.qd.w if frame is None else animation.geodesic_at(source, frame)
    return paths.belt_path(np.array(core_belt.as_belt_state(w)), SAMPLES)


def parts(display):
    """(curve, marker) children of a display, by role."""
    found = lookup.children_by_role(display)
    return found.get(roles.PATHS_CURVE), found.get(roles.PATHS_MARKER)


def refresh(display, frame=None):
    """Draw the source's path at ``frame`` (default: the properties) and move the marker to its end."""
    source = display.qd.paths_source
    curve, marker = parts(display)
    if source is None or curve is None:
        return
    points = paths.to_slice(path_of(source, frame)) * RADIUS
    spline = curve.data.splines[0]
    coordinates = np.ones((SAMPLES, 4))
    coordinates[:, :3] = points
    spline.points.foreach_set("co", coordinates.ravel())
    curve.data.update_tag()
    if marker is not None:
        marker.matrix_basis = Matrix.Translation(points[-1].tolist())


def shape_state(display, frame=None):
    """None: a display's shape is a curve, never a mesh (``mesh_shapes``)."""
    return None


def mesh_shapes(display, state):
    """None of a display's meshes changes shape (its curve does)."""
    return {}


def bake_targets(display):
    """What baking keeps of a display: the curve, whose shape changes, and the marker, which moves."""
    curve, marker = parts(display)
    return [curve] if curve is not None else [], [marker] if marker is not None else []


def written(display):
    """The objects whose data ``refresh`` writes: the curve."""
    return bake_targets(display)[0]


# The labels: (text, where in the slice's coordinates, in radii; size): the poles, i and k, the
# slice's name under the sphere.
LABELS = (
    ("1", (0.0, 1.22, 0.0), 0.13),
    ("\u22121", (0.0, -1.28, 0.0), 0.13),
    ("i", (1.2, 0.0, 0.0), 0.13),
    ("k", (0.19, -0.19, 1.04), 0.13),
    ("the j = 0 slice", (0.0, -1.66, 0.0), 0.085),
)
LABEL_FONT = objects.LABEL_FONT
PLATE = objects.PLATE


def add_display(context, source, location):
    """A paths display for a belt or a rig, at ``location``; returns its root."""
    collection = context.collection
    root = objects.link(collection, "Quaternion Paths", None, None, ROLE)
    root.location, root.empty_display_size = location, 0.1
    root.rotation_euler = (math.pi / 2, 0.0, 0.0)  # the demonstrator's frame: i right, 1 up, k towards you
    root.qd.paths_source = source
    objects.shell_sphere(collection, "Paths S2 Slice", root, RADIUS, (0.75, 0.8, 0.9, 0.15), 0.3, roles.PART)
    angles = np.linspace(0.0, 2.0 * np.pi, 97)
    equator = RADIUS * np.stack([np.cos(angles), np.zeros_like(angles), np.sin(angles)], axis=1)
    objects.polyline(
        collection,
        "Paths i-k Circle",
        equator,
        root,
        materials.material("QD Paths Circle", (0.45, 0.5, 0.6, 1.0)),
        0.002,
    )

    objects.polyline(
        collection,
        "Paths Curve",
        np.zeros((SAMPLES, 3)),
        root,
        materials.material("QD Paths Curve", (0.85, 0.2, 0.15, 1.0)),
        0.006,
        roles.PATHS_CURVE,
    )

    marker = objects.link(
        collection,
        "Paths Marker",
        meshes.uv_sphere(bpy.data.meshes.new("Paths Marker"), 0.025, rings=8, segments=16),
        root,
        roles.PATHS_MARKER,
    )
    marker.data.materials.append(materials.dark())
    objects.plated_labels(
        collection, root, "Paths", [(body, [RADIUS * c for c in place], size) for body, place, size in LABELS]
    )
    refresh(root)
    return root
