"""Objects in the scene: linking a part under its parent with its role, labels, see-through
shells, polylines, selection, and the scene setting the per-frame mesh writes need."""

import bpy
import numpy as np
from mathutils import Matrix, Vector

from . import assets, materials, meshes, roles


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


def text(collection, name, body, parent, matrix, size, mat, role=roles.PART):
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


def polyline(collection, name, points, parent, mat, depth, role=roles.PART):
    """A curve through ``points`` (n, 3) in the parent's coordinates, beveled ``depth`` round."""
    data = bpy.data.curves.new(name, type="CURVE")
    data.dimensions, data.bevel_depth = "3D", depth
    spline = data.splines.new("POLY")
    spline.points.add(len(points) - 1)
    coordinates = np.ones((len(points), 4))
    coordinates[:, :3] = points
    spline.points.foreach_set("co", coordinates.ravel())
    data.materials.append(mat)
    return link(collection, name, data, parent, role)


LABEL_FONT = "fonts/DejaVuSans.ttf"  # a 1 with its flag (Blender's own font's 1 reads as an l at this size)
PLATE = "plate"  # the vertex group of the plates behind the labels
PLATE_COLOUR = (0.86, 0.87, 0.9, 1.0)  # light: the dark labels read on it over the viewport's dark grey too
PLATE_PADDING = 0.2  # around a label, in its own size


def _plate(collection, root, label, size, prefix):
    """A flat light plate just behind a label, padded around its glyphs."""
    corners = [Vector(corner) for corner in label.evaluated_get(bpy.context.evaluated_depsgraph_get()).bound_box]
    pad = PLATE_PADDING * size
    x0, y0 = min(c.x for c in corners) - pad, min(c.y for c in corners) - pad
    x1, y1 = max(c.x for c in corners) + pad, max(c.y for c in corners) + pad
    mesh = bpy.data.meshes.new(f"{prefix} Label Plate")
    mesh.from_pydata([(x0, y0, -0.002), (x1, y0, -0.002), (x1, y1, -0.002), (x0, y1, -0.002)], [], [(0, 1, 2, 3)])
    mesh.materials.append(materials.flat(f"QD {prefix} Label Plate", PLATE_COLOUR))
    return link(collection, f"{prefix} Label Plate", mesh, root, roles.PART, label.matrix_basis.copy())


def plated_labels(collection, root, prefix, labels):
    """Dark labels ``(text, place in the root's coordinates, size)`` on light plates, facing the
    root's +z, as one mesh ``{prefix} Labels`` (a vertex group a label, PLATE for the plates), so
    that a saved file needs no font."""
    font = bpy.data.fonts.load(assets.path(LABEL_FONT), check_existing=True)
    texts = []
    for body, place, size in labels:
        texts.append(
            text(collection, f"{prefix} Label {body}", body, root, Matrix.Translation(place), size, materials.dark())
        )
        texts[-1].data.font = font
    plates = [_plate(collection, root, label, size, prefix) for label, (_, _, size) in zip(texts, labels)]
    holder = link(collection, f"{prefix} Labels", bpy.data.meshes.new(f"{prefix} Labels"), root, roles.PART)
    pieces = meshes.replace_mesh(holder, texts + plates, f"{prefix} Labels")
    for (body, _, _), vertices in zip(labels, pieces):
        holder.vertex_groups.new(name=body).add(list(vertices), 1.0, "REPLACE")
    holder.vertex_groups.new(name=PLATE).add([v for piece in pieces[len(texts) :] for v in piece], 1.0, "REPLACE")
    if not any(getattr(curve, "font", None) == font for curve in bpy.data.curves):  # its users may count stale
        bpy.data.fonts.remove(font)
    return holder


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
