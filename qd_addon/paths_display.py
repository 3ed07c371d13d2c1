"""Quaternion paths in the viewport (figures 4, 6 and 7): a curve on the S^2 slice of S^3.

A paths display draws the unit quaternions of its source on a translucent sphere, the slice
of S^3 whose j part is zero (``core.paths``: 1 at the top, -1 at the bottom, i to the
right, k towards the viewer): a belt's geodesic from 1 to q (figure 7, right), or the
quaternions a Dirac rig's deformation applies shell by shell (figures 4 and 6). A marker
follows the path's end: the tag's q, or the inner sphere's rotation. The driver keeps it
current every frame.
"""

import bpy
import numpy as np
from mathutils import Matrix

from . import animation, build, dirac_rig, driver, geometry
from .core import paths

RADIUS = 0.5
SAMPLES = 129


def path_of(source, frame=None):
    """The quaternions of a belt's geodesic or of a rig's deformation, shape (SAMPLES, 4)."""
    if source.qd_dirac.is_rig:
        settings = source.qd_dirac
        mode, s, t = (settings.mode, settings.s, settings.t) if frame is None else \
            dirac_rig.parameters_at(source, frame)
        if mode == "trick":
            return paths.belt_trick_path(t, SAMPLES)
        return paths.unfurling_path(2.0 * t - 1.0 if mode == "spin" else s, t, SAMPLES)
    w = source.qd.w if frame is None else animation.geodesic_at(source, frame)
    return paths.belt_path(np.array(driver.belt_state(w)), SAMPLES)


def parts(display):
    found = {child.qd.role: child for child in display.children}
    return found.get("PATHS_CURVE"), found.get("PATHS_MARKER")


def refresh(display, frame=None):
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


def add_display(context, source, location):
    """A paths display for a belt or a rig, at ``location``; returns its root."""
    collection = context.collection
    root = bpy.data.objects.new("Quaternion Paths", None)
    collection.objects.link(root)
    root.location, root.empty_display_size = location, 0.1
    root.qd.role, root.qd.paths_source = "PATHS", source

    sphere = bpy.data.objects.new("Paths S2 Slice", geometry.uv_sphere(bpy.data.meshes.new("Paths S2 Slice"),
                                                                         RADIUS))
    collection.objects.link(sphere)
    sphere.parent, sphere.qd.role = root, "PART"
    shell = build.material("QD Paths Sphere", (0.75, 0.8, 0.9, 0.15), roughness=0.3)
    build.see_through(shell)
    sphere.data.materials.append(shell)

    data = bpy.data.curves.new("Paths Curve", type="CURVE")
    data.dimensions, data.bevel_depth = "3D", 0.006
    data.splines.new("POLY").points.add(SAMPLES - 1)
    data.materials.append(build.material("QD Paths Curve", (0.85, 0.2, 0.15, 1.0)))
    curve = bpy.data.objects.new("Paths Curve", data)
    collection.objects.link(curve)
    curve.parent, curve.qd.role = root, "PATHS_CURVE"

    marker = bpy.data.objects.new("Paths Marker", geometry.uv_sphere(bpy.data.meshes.new("Paths Marker"), 0.025,
                                                                       rings=8, segments=16))
    collection.objects.link(marker)
    marker.parent, marker.qd.role = root, "PATHS_MARKER"
    marker.data.materials.append(build.dark())
    for pole, height in (("1", RADIUS + 0.06), ("-1", -RADIUS - 0.1)):
        build.text(collection, f"Paths {pole}", pole, root, Matrix.Translation((0.0, 0.0, height)), 0.07,
                   build.dark())
    refresh(root)
    return root
