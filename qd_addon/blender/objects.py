"""Objects in the scene: linking a part under its parent with its role, labels, see-through
shells, selection, and the scene setting the per-frame mesh writes need."""

import bpy
from mathutils import Matrix, Vector

from . import materials, meshes


def link(collection, name, data, parent, role, matrix=None):
    """A new object of ``data`` in ``collection``, under ``parent``, with ``obj.qd.role`` set."""
    obj = bpy.data.objects.new(name, data)
    collection.objects.link(obj)
    obj.parent = parent
    obj.qd.role = role
    if matrix is not None:
        obj.matrix_basis = matrix
    return obj


def frame(right, up, location):
    """The matrix whose x, y, z axes are right, up and right x up, at location."""
    right, up = Vector(right), Vector(up)
    matrix = Matrix((right, up, right.cross(up))).transposed().to_4x4()
    matrix.translation = location
    return matrix


def text(collection, name, body, parent, matrix, size, mat, role="PART"):
    """A centred label: a text object in the material ``mat``."""
    curve = bpy.data.curves.new(name, type="FONT")
    curve.body = body
    curve.size = size
    curve.align_x = "CENTER"
    curve.align_y = "CENTER"
    curve.materials.append(mat)
    return link(collection, name, curve, parent, role, matrix)


def shell_sphere(collection, name, parent, radius, colour, roughness, role):
    """A see-through sphere about the parent's origin (the Dirac belts' outer sphere, the
    paths display's S^2 slice)."""
    sphere = link(collection, name, meshes.uv_sphere(bpy.data.meshes.new(name), radius), parent, role)
    sphere.data.materials.append(materials.see_through(f"QD {name}", colour, roughness))
    return sphere


def select_only(context, obj):
    """Make ``obj`` the only selected object and the active one."""
    for selected in context.selected_objects:
        selected.select_set(False)
    obj.select_set(True)
    context.view_layer.objects.active = obj


def require_interface_lock(scene):
    """Renders of this scene lock the interface: the add-on's frame handler writes meshes
    while Blender renders, which crashes an unlocked render job."""
    scene.render.use_lock_interface = True
