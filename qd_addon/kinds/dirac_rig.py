"""Dirac belts in Blender (section 3): a hollow ball whose belts the global deformations move.

A rig is an empty (role DIRAC_RIG, its settings in ``obj.qd_dirac``) with four children: the
belts (one mesh, its topology built once), the inner object (a sphere or cube, or any mesh the
user picks; it turns with the inner sphere), the outer sphere, drawn as a see-through shell,
and the i, j, k axes beside it. The belts are thin solids with the demonstrator's colours,
amber on top and blue underneath, so that a twist reads at a glance; the sphere or cube made
for the inner object has caps (faces) in the axes' colours where i, j and k leave it, so that
its turning reads, and that after 720 degrees it is back where it started. A kind of driven
object (see ``handlers``): ``refresh`` deforms the belts every frame from the keyable s and t.
"""

import math
from functools import lru_cache

import bpy
import numpy as np
from mathutils import Matrix, Quaternion, Vector

from ..blender import animation, lookup, materials, meshes, objects, roles, validation
from ..core import dirac
from ..presentation import topology
from . import demonstrator_rig

ROLE = roles.DIRAC_RIG
ROLES = (  # the roles of its objects: (identifier, name, description, the number files store), for obj.qd.role
    (roles.DIRAC_RIG, "Dirac Rig", "A Dirac belts rig: it carries the deformation's s and t", 5),
    (roles.DIRAC_BELTS, "Dirac Belts", "The belts of a Dirac belts rig", 6),
    (roles.DIRAC_INNER, "Dirac Inner", "The inner object of a Dirac belts rig: it turns with the inner sphere", 7),
    (roles.DIRAC_OUTER, "Dirac Outer", "The outer sphere of a Dirac belts rig", 8),
)
STAMPED = False
THICKNESS = 0.12  # the belts' half thickness, in half widths (the demonstrator's belt: 0.004 / 0.06)
CAP = 0.8  # a face of the inner sphere or cube whose direction is within acos(0.8) of +i, +j or +k
AXES = ("i", "j", "k")


@lru_cache(maxsize=16)
def _undeformed(count, half_width, r0, radial, across):
    points = dirac.slab_points(count, half_width, THICKNESS * half_width, r0, radial, across)
    points.setflags(write=False)
    return points


SHAPE = ("count", "half_width", "r0", "radial", "across")


def undeformed(settings):
    """The belts' points before any deformation (ValueError naming a setting out of its range)."""
    return _undeformed(*validation.check(settings, SHAPE))


def parts(rig):
    """(belts, inner, outer) children of a rig, by role."""
    found = lookup.children_by_role(rig)
    return found.get(roles.DIRAC_BELTS), found.get(roles.DIRAC_INNER), found.get(roles.DIRAC_OUTER)


def belt_materials():
    """The belts' top, bottom and edge materials: the demonstrator's amber, blue and dark."""
    return [
        *(materials.material(name, colour) for name, colour in demonstrator_rig.BELT_COLOURS.items()),
        materials.dark(),
    ]


def build_topology(belts, settings):
    """The belts' faces as thin solids: the top faces amber, the bottom ones blue, both smooth;
    the long sides dark (a rig saved with other materials gets these)."""
    faces, slots = topology.slab_faces(settings.count, settings.radial, settings.across)
    if list(belts.data.materials) != belt_materials():
        belts.data.materials.clear()
        for mat in belt_materials():
            belts.data.materials.append(mat)
    meshes.write_topology(
        belts.data, 2 * settings.count * settings.radial * settings.across, faces, slots, smooth=slots != topology.EDGE
    )


def parameters_at(rig, frame):
    """(mode, s, t) at ``frame``, from the F-curves when animated (the mode is keyed too, as its
    index in ``core.dirac.MODES``, the order of QD_DiracSettings.mode's items)."""
    settings = rig.qd_dirac
    s, t = validation.check(settings, ("s", "t"))
    mode, values = settings.mode, {"qd_dirac.s": s, "qd_dirac.t": t}
    curves = animation.fcurve_collection(rig)
    for path in values:
        curve = curves.find(path) if curves else None
        if curve is not None and not curve.mute:
            values[path] = min(max(curve.evaluate(frame), -1.0 if path.endswith("s") else 0.0), 1.0)
    keyed_mode = curves.find("qd_dirac.mode") if curves else None
    if keyed_mode is not None and not keyed_mode.mute:
        mode = dirac.MODES[min(max(round(keyed_mode.evaluate(frame)), 0), len(dirac.MODES) - 1)]
    return mode, values["qd_dirac.s"], values["qd_dirac.t"]


def refresh(rig, frame=None):
    """Deform the belts and turn the inner object to the state at ``frame`` (default: properties)."""
    _deform(rig, frame)


def rebuild(rig):
    """``refresh`` with the belts' topology built again (their shape settings changed)."""
    _deform(rig, None, rebuild=True)


def _deform(rig, frame, rebuild=False):
    settings = rig.qd_dirac
    belts, inner, _ = parts(rig)
    if belts is None:
        return
    if rebuild or len(belts.data.vertices) != undeformed(settings).size // 3:
        build_topology(belts, settings)
    mode, s, t = shape_state(rig, frame)
    meshes.write_positions(belts.data, mesh_shapes(rig, (mode, s, t))[belts])
    if inner is not None:
        q = dirac.inner_rotation(mode, s, t, settings.r0)
        inner.matrix_basis = Matrix.LocRotScale(None, Quaternion(q.tolist()), inner.matrix_basis.to_scale())


def shape_state(rig, frame=None):
    """(mode, s, t) at ``frame`` (default: the properties)."""
    if frame is None:
        return (rig.qd_dirac.mode, *validation.check(rig.qd_dirac, ("s", "t")))
    return parameters_at(rig, frame)


def mesh_shapes(rig, state):
    """The belts' vertices ``refresh`` writes for the state (mode, s, t), by object (none without belts)."""
    belts = parts(rig)[0]
    if belts is None:
        return {}
    mode, s, t = state
    moved = dirac.deform(undeformed(rig.qd_dirac), mode, s, t, rig.qd_dirac.r0).astype(np.float32)
    return {belts: moved.reshape(-1, 3)}


def bake_targets(rig):
    """What baking keeps of a rig: the belts, whose shape changes, and the inner object, which turns."""
    belts, inner, _ = parts(rig)
    return [belts] if belts is not None else [], [inner] if inner is not None else []


def written(rig):
    """The objects whose mesh ``refresh`` writes: the belts."""
    return bake_targets(rig)[0]


def _inner_mesh(shape, r0):
    """The inner sphere or cube, grey with a cap in the axis colour where +i, +j and +k leave it:
    the cube's faces; on the sphere, round caps just above its surface."""
    mesh = bpy.data.meshes.new("Dirac Inner")
    if shape == "CUBE":
        half = 0.98 * r0 / math.sqrt(3)  # the cube's corners just inside the inner sphere
        meshes.box(mesh, (-half, -half, -half), (half, half, half))
        centres = np.empty(3 * len(mesh.polygons))
        mesh.polygons.foreach_get("center", centres)
        directions = centres.reshape(-1, 3) / np.linalg.norm(centres.reshape(-1, 3), axis=1, keepdims=True)
        slots = np.where(directions.max(axis=1) > CAP, 1 + directions.argmax(axis=1), 0)
    else:
        slots = _capped_sphere(mesh, 0.98 * r0)
    mesh.materials.append(materials.material("QD Dirac Inner", (0.92, 0.92, 0.88, 1.0)))
    for axis in AXES:
        mesh.materials.append(materials.material(f"QD Axis {axis}", materials.AXIS_COLOURS[axis]))
    mesh.polygons.foreach_set("material_index", np.asarray(slots, dtype=np.int32))
    mesh.update()
    return mesh


def _capped_sphere(mesh, radius, rings=6, segments=48):
    """A sphere and three round caps, each ``rings`` rings about +i, +j or +k out to the angle
    acos(CAP), 0.3% above the sphere (a lat-long sphere's own faces would give staircase edges).
    Returns each face's material slot: 0 the sphere, 1, 2, 3 the caps of i, j, k."""
    sphere = meshes.uv_sphere(bpy.data.meshes.new("Dirac Inner Sphere"), radius, rings=24, segments=segments)
    vertices = [np.array([tuple(v.co) for v in sphere.vertices])]
    faces = [np.array([tuple(p.vertices) for p in sphere.polygons if p.loop_total == 4])]
    triangles = [tuple(p.vertices) for p in sphere.polygons if p.loop_total == 3]
    bpy.data.meshes.remove(sphere)
    quad_slots, triangle_slots = [np.zeros(len(faces[0]), dtype=int)], [0] * len(triangles)
    polar = np.linspace(0.0, math.acos(CAP), rings + 1)[1:, None]
    phi = np.linspace(0.0, 2.0 * math.pi, segments, endpoint=False)[None, :]
    local = np.stack(
        [np.sin(polar) * np.cos(phi), np.sin(polar) * np.sin(phi), np.cos(polar) * np.ones_like(phi)], axis=-1
    ).reshape(-1, 3)
    local = 1.003 * radius * np.vstack([local, [[0.0, 0.0, 1.0]]])
    ring, step = np.meshgrid(np.arange(rings - 1), np.arange(segments), indexing="ij")
    a, b = ring * segments + step, ring * segments + (step + 1) % segments
    quads = np.stack([a, a + segments, b + segments, b], axis=-1).reshape(-1, 4)  # wound outwards
    fan = [(rings * segments, n, (n + 1) % segments) for n in range(segments)]
    for slot, turn in enumerate(((2, 0, 1), (1, 2, 0), (0, 1, 2)), start=1):  # local z to +i, +j, +k (turned)
        offset = sum(len(v) for v in vertices)
        vertices.append(local[:, turn])
        faces.append(quads + offset)
        quad_slots.append(np.full(len(quads), slot))
        triangles += [tuple(index + offset for index in triangle) for triangle in fan]
        triangle_slots += [slot] * len(fan)
    mesh.from_pydata(np.vstack(vertices).tolist(), [], [*np.vstack(faces).tolist(), *triangles])
    mesh.polygons.foreach_set("use_smooth", np.ones(len(mesh.polygons), dtype=bool))
    mesh.update()
    return np.concatenate([*quad_slots, triangle_slots])


def _add_axes(collection, rig):
    """The i, j, k arrows and labels beside the ball (lower left, outside the outer sphere), one
    mesh, as the demonstrator has them: in the rig's frame, the paper's, i, j, k along its x, y,
    z, the labels facing +k."""
    holder = objects.link(collection, "Dirac Axes", bpy.data.meshes.new("Dirac Axes"), rig, roles.PART)
    pieces = demonstrator_rig.axes(collection, holder, origin=Vector((-1.5, -0.8, 0.0)), length=0.4, label_size=0.2)
    demonstrator_rig.replace_with_labelled(holder, pieces, "Dirac Axes")
    return holder


def add_rig(context, location=(0.0, 0.0, 0.0), count=8, r0=0.3, inner_shape="SPHERE", inner_object=None):
    """Create a Dirac belts rig; returns the rig (the root empty). ``inner_object``, a mesh the
    user chose, becomes the inner object; otherwise an ``inner_shape`` (SPHERE or CUBE) is made."""
    collection = context.collection
    rig = objects.link(collection, "Dirac Belts", None, None, ROLE)
    rig.location = location
    rig.rotation_euler = demonstrator_rig.PAPER_TO_WORLD  # j up, k towards the front, as the demonstrator
    rig.empty_display_size = 0.2
    settings = rig.qd_dirac
    settings.count, settings.r0 = count, r0

    objects.link(collection, "Dirac Belts Strips", bpy.data.meshes.new("Dirac Belts Strips"), rig, roles.DIRAC_BELTS)
    objects.shell_sphere(collection, "Dirac Outer Sphere", rig, 1.0, (0.7, 0.8, 0.95, 0.12), 0.2, roles.DIRAC_OUTER)
    _add_axes(collection, rig)
    if inner_object is None:
        inner_object = objects.link(collection, "Dirac Inner", _inner_mesh(inner_shape, r0), rig, roles.DIRAC_INNER)
    inner_object.parent, inner_object.qd.role = rig, roles.DIRAC_INNER
    inner_object.matrix_parent_inverse = Matrix.Identity(4)
    inner_object.location = (0.0, 0.0, 0.0)
    objects.require_interface_lock(context.scene)
    rebuild(rig)
    return rig


def keyframe_sequence(rig, scene, mode, phases):
    """Key s and t from the current frame: ``phases`` is a list of (s0, t0, s1, t1, frames).

    Keys from the current frame on are replaced, like the demonstrator's (``animation``); the
    mode is keyed with constant interpolation, so earlier motion keeps its own.
    Returns the last frame. ValueError naming a setting out of its range (saved, or written as an
    ID property, past the property's range), before anything is changed.
    """
    validation.check(rig.qd_dirac, (*SHAPE, "s", "t"))  # what setting the mode refreshes the belts with
    rig.qd_dirac.mode = mode
    start = scene.frame_current
    animation.keyframe_values(rig, {("qd_dirac.mode", 0): ([start], [dirac.MODES.index(mode)])}, "CONSTANT")
    frames, values = [start], [(phases[0][0], phases[0][1])]
    for s0, t0, s1, t1, length in phases:
        tau = np.arange(1, length + 1) / length
        frames.extend(frames[-1] + np.arange(1, length + 1))
        values.extend(zip(s0 + (s1 - s0) * tau, t0 + (t1 - t0) * tau))
    animation.keyframe_values(
        rig, {("qd_dirac.s", 0): (frames, [v[0] for v in values]), ("qd_dirac.t", 0): (frames, [v[1] for v in values])}
    )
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
