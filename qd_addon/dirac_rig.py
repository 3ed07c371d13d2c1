"""Dirac belts in Blender (section 3): a hollow ball whose belts the global deformations move.

A rig is an empty (``obj.qd_dirac.is_rig``, role DIRAC_RIG) with three children: the belts (one mesh, its
topology built once), the inner object (a sphere or cube, or any mesh the user picks; it
turns with the inner sphere) and the outer sphere, drawn as a see-through shell. The
driver (``driver.on_frame_change``) moves the belts every frame from the keyable s and t.
"""

import math
from functools import lru_cache

import bpy
import numpy as np
from mathutils import Matrix, Quaternion

from . import animation, build, geometry
from .core import dirac

PALETTE = ((0.9, 0.3, 0.2, 1), (0.95, 0.7, 0.2, 1), (0.3, 0.7, 0.3, 1), (0.2, 0.5, 0.9, 1),
           (0.6, 0.35, 0.85, 1), (0.2, 0.75, 0.75, 1), (0.85, 0.45, 0.65, 1), (0.5, 0.5, 0.5, 1))


@lru_cache(maxsize=16)
def _undeformed(count, half_width, r0, radial, across):
    points = dirac.belt_points(count, half_width, r0, radial, across)
    points.setflags(write=False)
    return points


def undeformed(settings):
    return _undeformed(settings.count, settings.half_width, settings.r0, settings.radial, settings.across)


def grid_faces(count, radial, across):
    """Quads of ``count`` grids of radial x across vertices, and each face's belt."""
    r, a = np.meshgrid(np.arange(radial - 1), np.arange(across - 1), indexing="ij")
    corner = (r * across + a).ravel()
    one = np.stack([corner, corner + across, corner + across + 1, corner + 1], axis=1)
    faces = np.concatenate([one + belt * radial * across for belt in range(count)])
    return faces, np.repeat(np.arange(count), len(one))


def parts(rig):
    """(belts, inner, outer) children of a rig, by role."""
    found = {child.qd.role: child for child in rig.children}
    return found.get("DIRAC_BELTS"), found.get("DIRAC_INNER"), found.get("DIRAC_OUTER")


def build_topology(belts, settings):
    faces, belt_of_face = grid_faces(settings.count, settings.radial, settings.across)
    mesh = belts.data
    mesh.clear_geometry()
    mesh.from_pydata(undeformed(settings).reshape(-1, 3).tolist(), [], faces.tolist())
    mesh.polygons.foreach_set("material_index", (belt_of_face % len(PALETTE)).astype(np.int32))
    mesh.polygons.foreach_set("use_smooth", np.ones(len(faces), dtype=bool))
    mesh.update()


def parameters_at(rig, frame):
    """(mode, s, t) at ``frame``, from the F-curves when animated (the mode is keyed too, as its
    index in ``core.dirac.MODES``, the order of QD_DiracSettings.mode's items)."""
    settings = rig.qd_dirac
    mode, values = settings.mode, {"qd_dirac.s": settings.s, "qd_dirac.t": settings.t}
    curves = animation.fcurve_collection(rig)
    for path in values:
        curve = curves.find(path) if curves else None
        if curve is not None and not curve.mute:
            values[path] = min(max(curve.evaluate(frame), -1.0 if path.endswith("s") else 0.0), 1.0)
    keyed_mode = curves.find("qd_dirac.mode") if curves else None
    if keyed_mode is not None and not keyed_mode.mute:
        mode = dirac.MODES[min(max(round(keyed_mode.evaluate(frame)), 0), len(dirac.MODES) - 1)]
    return mode, values["qd_dirac.s"], values["qd_dirac.t"]


def refresh(rig, frame=None, rebuild=False):
    """Deform the belts and turn the inner object to the state at ``frame`` (default: properties)."""
    settings = rig.qd_dirac
    belts, inner, _ = parts(rig)
    if belts is None:
        return
    if rebuild or len(belts.data.vertices) != settings.count * settings.radial * settings.across:
        build_topology(belts, settings)
    mode, s, t = (settings.mode, settings.s, settings.t) if frame is None else parameters_at(rig, frame)
    points = undeformed(settings)
    moved = dirac.deform(points, mode, s, t, settings.r0).astype(np.float32)
    geometry.write_positions(belts.data, moved.reshape(-1, 3))
    if inner is not None:
        q = dirac.inner_rotation(mode, s, t, settings.r0)
        inner.matrix_basis = Matrix.LocRotScale(None, Quaternion(q.tolist()), inner.matrix_basis.to_scale())


def add_rig(context, location=(0.0, 0.0, 0.0), count=8, r0=0.3, inner_shape="SPHERE", inner_object=None):
    """Create a Dirac belts rig; returns the rig (the root empty)."""
    collection = context.collection
    rig = bpy.data.objects.new("Dirac Belts", None)
    collection.objects.link(rig)
    rig.location = location
    rig.empty_display_size = 0.2
    settings = rig.qd_dirac
    settings.is_rig, settings.count, settings.r0 = True, count, r0
    rig.qd.role = "DIRAC_RIG"

    belts = bpy.data.objects.new("Dirac Belts Strips", bpy.data.meshes.new("Dirac Belts Strips"))
    collection.objects.link(belts)
    belts.parent, belts.qd.role = rig, "DIRAC_BELTS"
    for n, colour in enumerate(PALETTE):
        belts.data.materials.append(build.material(f"QD Dirac Belt {n}", colour))

    outer = bpy.data.objects.new("Dirac Outer Sphere", geometry.uv_sphere(bpy.data.meshes.new("Dirac Outer Sphere"), 1.0))
    collection.objects.link(outer)
    outer.parent, outer.qd.role = rig, "DIRAC_OUTER"
    shell = build.material("QD Dirac Shell", (0.7, 0.8, 0.95, 0.12), roughness=0.2)
    build.see_through(shell)
    outer.data.materials.append(shell)

    if inner_object is None:
        mesh = bpy.data.meshes.new("Dirac Inner")
        if inner_shape == "CUBE":
            half = 0.98 * r0 / math.sqrt(3)  # the cube's corners just inside the inner sphere
            geometry.box(mesh, (-half, -half, -half), (half, half, half))
        else:
            geometry.uv_sphere(mesh, 0.98 * r0, rings=16, segments=32)
        inner_object = bpy.data.objects.new("Dirac Inner", mesh)
        collection.objects.link(inner_object)
        inner_object.data.materials.append(build.material("QD Dirac Inner", (0.92, 0.92, 0.88, 1.0)))
    inner_object.parent, inner_object.qd.role = rig, "DIRAC_INNER"
    inner_object.matrix_parent_inverse = Matrix.Identity(4)
    inner_object.location = (0.0, 0.0, 0.0)
    refresh(rig, rebuild=True)
    return rig


def keyframe_sequence(rig, scene, mode, phases):
    """Key s and t from the current frame: ``phases`` is a list of (s0, t0, s1, t1, frames).

    Keys from the current frame on are replaced, like the demonstrator's (``animation``); the
    mode is keyed with constant interpolation, so earlier motion keeps its own.
    Returns the last frame.
    """
    rig.qd_dirac.mode = mode
    start = scene.frame_current
    animation.keyframe_values(rig, {("qd_dirac.mode", 0): ([start], [dirac.MODES.index(mode)])}, "CONSTANT")
    frames, values = [start], [(phases[0][0], phases[0][1])]
    for s0, t0, s1, t1, length in phases:
        tau = np.arange(1, length + 1) / length
        frames.extend(frames[-1] + np.arange(1, length + 1))
        values.extend(zip(s0 + (s1 - s0) * tau, t0 + (t1 - t0) * tau))
    animation.keyframe_values(rig, {("qd_dirac.s", 0): (frames, [v[0] for v in values]),
                                    ("qd_dirac.t", 0): (frames, [v[1] for v in values])})
    end = int(frames[-1])
    scene.frame_end = max(scene.frame_end, end)
    scene.frame_set(end)
    return end


def belt_trick(rig, scene, frames=96):
    """The belt trick B_t: t from 0 to 1 (figure 3, global form)."""
    return keyframe_sequence(rig, scene, "trick", [(0.0, 0.0, 0.0, 1.0, frames)])


def unfurl(rig, scene, frames=96):
    """The unfurling: s from -1 to 1 at t = 0 (720 degrees in), then t from 0 to 1 at s = 1 (figure 5)."""
    return keyframe_sequence(rig, scene, "unfurl", [(-1.0, 0.0, 1.0, 0.0, frames), (1.0, 0.0, 1.0, 1.0, frames)])


def spin(rig, scene, frames=144, turns=1):
    """A continuous spin of the inner object through 720 degrees a turn, the belts never tangling."""
    return keyframe_sequence(rig, scene, "spin", [(0.0, 0.0, 0.0, 1.0, frames)] * turns)
