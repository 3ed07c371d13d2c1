"""Meshes: primitives (box, arrow, sphere, tube), topology written from index arrays, per-frame
vertex writes, and parts merged into one mesh.

Per frame only vertex positions change, written through the ``position`` attribute from a
float32 buffer, the fastest way into a mesh; topology is written once per shape
(``benchmarks/bench_frame_set.py`` has the measurements).
"""

import bmesh
import bpy
import numpy as np


def write_topology(mesh, vertex_count, faces, materials=None, smooth=None):
    """Replace the mesh's geometry: ``vertex_count`` vertices at the origin and ``faces``
    (an (n, k) index array), with per-face material slots and smooth flags if given."""
    mesh.clear_geometry()
    mesh.from_pydata(np.zeros((vertex_count, 3)).tolist(), [], np.asarray(faces).tolist())
    if materials is not None:
        mesh.polygons.foreach_set("material_index", np.asarray(materials, dtype=np.int32))
    if smooth is not None:
        mesh.polygons.foreach_set("use_smooth", np.array(np.broadcast_to(smooth, len(faces)), dtype=bool))
    mesh.update()


def edge_vertices(mesh):
    """The mesh's edges as an (n, 2) array of vertex indices."""
    edges = np.empty(2 * len(mesh.edges), dtype=np.int32)
    mesh.edges.foreach_get("vertices", edges)
    return edges.reshape(-1, 2)


def mark_sharp(mesh, sharp):
    """Mark the edges flagged in ``sharp`` (one bool an edge) sharp for smooth shading."""
    attribute = mesh.attributes.get("sharp_edge") or mesh.attributes.new("sharp_edge", "BOOLEAN", "EDGE")
    attribute.data.foreach_set("value", np.asarray(sharp, dtype=bool))
    mesh.update()


def write_positions(mesh, vertices):
    """Move the mesh's vertices to ``vertices`` (float32, shape (n, 3)) without touching topology.

    The buffer goes in through the ``position`` attribute, which tags nothing: Blender 4.2 to
    5.1 would keep the bounds of the previous shape (the viewport culls by them) and
    ``mesh.update()`` does not reset them. Assigning the first vertex through its RNA property
    runs Blender's own update for moved vertices (bounds, normals, the depsgraph's tag).
    """
    mesh.attributes["position"].data.foreach_set("vector", vertices.ravel())
    if len(vertices):
        mesh.vertices[0].co = vertices[0].tolist()
    else:
        mesh.update()


def _from_arrays(mesh, vertices, faces, smooth=False):
    mesh.from_pydata(np.asarray(vertices, dtype=float).tolist(), [], [list(face) for face in faces])
    if smooth:
        mesh.polygons.foreach_set("use_smooth", np.ones(len(mesh.polygons), dtype=bool))
    mesh.update()
    return mesh


def box(mesh, low, high):
    """A box mesh from corner ``low`` to corner ``high``."""
    (x0, y0, z0), (x1, y1, z1) = low, high
    vertices = [(x, y, z) for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)]
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return _from_arrays(mesh, vertices, faces)


def arrow(mesh, length, radius, head_length, head_radius, segments=16):
    """An arrow along +z from the origin: a shaft and a cone."""
    angles = 2 * np.pi * np.arange(segments) / segments
    ring = np.stack([np.cos(angles), np.sin(angles), np.zeros(segments)], axis=1)
    shaft_top = length - head_length
    vertices = np.vstack(
        [
            radius * ring,
            radius * ring + [0, 0, shaft_top],
            head_radius * ring + [0, 0, shaft_top],
            [[0, 0, length], [0, 0, 0]],
        ]
    )
    tip, base = 3 * segments, 3 * segments + 1
    faces = []
    for n in range(segments):
        m = (n + 1) % segments
        faces.append((n, m, segments + m, segments + n))
        faces.append((2 * segments + n, 2 * segments + m, tip))
        faces.append((m, n, base))
        faces.append((segments + n, segments + m, 2 * segments + m, 2 * segments + n))
    return _from_arrays(mesh, vertices, faces)


def uv_sphere(mesh, radius, rings=24, segments=48):
    """A UV sphere mesh of ``radius`` about the origin, smooth shaded."""
    theta = np.linspace(0, np.pi, rings + 1)[1:-1]
    phi = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    ring_points = np.stack(
        [
            np.outer(np.sin(theta), np.cos(phi)),
            np.outer(np.sin(theta), np.sin(phi)),
            np.outer(np.cos(theta), np.ones(segments)),
        ],
        axis=-1,
    ).reshape(-1, 3)
    vertices = np.vstack([ring_points, [[0, 0, 1], [0, 0, -1]]]) * radius
    top, bottom = len(ring_points), len(ring_points) + 1
    faces = []
    for ring in range(rings - 2):
        for n in range(segments):
            m = (n + 1) % segments
            a, b = ring * segments, (ring + 1) * segments
            faces.append((a + n, b + n, b + m, a + m))
    for n in range(segments):
        m = (n + 1) % segments
        faces.append((top, n, m))
        faces.append((bottom, (rings - 2) * segments + m, (rings - 2) * segments + n))
    return _from_arrays(mesh, vertices, faces, smooth=True)


def tube(mesh, points, radius, segments=8, closed=False):
    """A tube of ``radius`` along the polyline ``points`` (n, 3): a ring of ``segments`` vertices
    about each point, square to the line, its frame carried along without twisting (projected
    from one point to the next); joined round to the start if ``closed``. Smooth shaded, open at
    the ends. A mesh, not a beveled curve: its vertices are what is drawn."""
    points = np.asarray(points, dtype=float)
    ahead = np.roll(points, -1, axis=0) if closed else np.vstack([points[1:], 2 * points[-1:] - points[-2:-1]])
    behind = np.roll(points, 1, axis=0) if closed else np.vstack([2 * points[:1] - points[1:2], points[:-1]])
    tangents = ahead - behind
    tangents /= np.linalg.norm(tangents, axis=1)[:, None]
    helper = np.eye(3)[np.argmin(np.abs(tangents[0]))]
    normals = [np.cross(tangents[0], helper)]
    for tangent in tangents[1:]:  # one step a point
        normal = normals[-1] - (normals[-1] @ tangent) * tangent
        normals.append(normal)
    normals = np.array(normals)
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    binormals = np.cross(tangents, normals)
    angles = 2 * np.pi * np.arange(segments) / segments
    rings = points[:, None] + radius * (
        np.cos(angles)[None, :, None] * normals[:, None] + np.sin(angles)[None, :, None] * binormals[:, None]
    )
    count = len(points)
    steps = count if closed else count - 1
    faces = [
        (a * segments + n, a * segments + (n + 1) % segments, b * segments + (n + 1) % segments, b * segments + n)
        for a, b in ((step, (step + 1) % count) for step in range(steps))
        for n in range(segments)
    ]
    return _from_arrays(mesh, rings.reshape(-1, 3), faces, smooth=True)


def geometry_group(name, build):
    """The Geometry Nodes group ``name``, made once per file: a geometry in and out, its nodes
    added by ``build(tree, its group input node, its group output node)``."""
    existing = bpy.data.node_groups.get(name)
    if existing is not None:
        return existing
    tree = bpy.data.node_groups.new(name, "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    build(tree, tree.nodes.new("NodeGroupInput"), tree.nodes.new("NodeGroupOutput"))
    return tree


def merged_mesh(parts, name):
    """Join ``parts`` (mesh or text objects, each placed by its matrix_basis) into a new mesh,
    and remove them. Returns the mesh and each part's vertex indices in it (ranges, in order).
    Materials shared by parts get one slot."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    joined, materials, pieces = bmesh.new(), [], []
    for part in parts:
        piece = bpy.data.meshes.new_from_object(part.evaluated_get(depsgraph))
        piece.transform(part.matrix_basis)
        for mat in piece.materials:
            if mat not in materials:
                materials.append(mat)
        slots = [materials.index(mat) for mat in piece.materials] or [0]
        piece.polygons.foreach_set("material_index", [slots[p.material_index] for p in piece.polygons])
        start = len(joined.verts)
        joined.from_mesh(piece)
        pieces.append(range(start, len(joined.verts)))
        bpy.data.meshes.remove(piece)
    mesh = bpy.data.meshes.new(name)
    joined.to_mesh(mesh)
    joined.free()
    for mat in materials:
        mesh.materials.append(mat)
    for part in parts:
        data, kind = part.data, part.type
        bpy.data.objects.remove(part)
        if data is not None and data.users == 0:
            (bpy.data.curves if kind == "FONT" else bpy.data.meshes).remove(data)
    return mesh, pieces


def replace_mesh(obj, parts, name):
    """Give ``obj`` the merged mesh of ``parts`` (see ``merged_mesh``); its old mesh goes if unused.
    Returns each part's vertex indices."""
    old = obj.data
    obj.data, pieces = merged_mesh(parts, name)
    if old.users == 0:
        bpy.data.meshes.remove(old)
    return pieces
