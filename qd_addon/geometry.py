"""Meshes of the demonstrator: the belt's topology (built once) and its per-frame vertices.

The belt is a thin solid ribbon (``core.belt.ribbon_vertices``): its top and bottom faces
get different materials, so a twist reads at a glance in every engine, the solid viewport
included. Per frame only the vertex positions change, written through the ``position``
attribute from a float32 buffer (the fastest path, see DESIGN.md).
"""

import numpy as np

FRONT, BACK, EDGE = 0, 1, 2  # material slots of the belt


def ribbon_faces(samples):
    """Quads of the ribbon and their material slots; vertex 4k + c is corner c at sample k.

    Corners: 0 (+b, +n), 1 (-b, +n), 2 (+b, -n), 3 (-b, -n). Faces wind outwards.
    """
    k = 4 * np.arange(samples - 1)[:, None]
    top = k + [0, 1, 5, 4]
    bottom = k + [2, 6, 7, 3]
    side_plus = k + [0, 4, 6, 2]
    side_minus = k + [1, 3, 7, 5]
    last = 4 * (samples - 1)
    caps = np.array([[0, 2, 3, 1], [last, last + 1, last + 3, last + 2]])
    faces = np.vstack([top, bottom, side_plus, side_minus, caps])
    materials = np.repeat([FRONT, BACK, EDGE, EDGE, EDGE], [samples - 1] * 4 + [2])
    return faces, materials


def build_belt_topology(mesh, samples):
    """Replace the mesh's geometry with the ribbon's topology for ``samples`` samples."""
    faces, materials = ribbon_faces(samples)
    mesh.clear_geometry()
    mesh.from_pydata(np.zeros((4 * samples, 3)).tolist(), [], faces.tolist())
    mesh.polygons.foreach_set("material_index", materials.astype(np.int32))
    mesh.polygons.foreach_set("use_smooth", (materials != EDGE))
    edges = np.empty(2 * len(mesh.edges), dtype=np.int32)
    mesh.edges.foreach_get("vertices", edges)
    edges = edges.reshape(-1, 2)
    along = (edges[:, 0] % 4 == edges[:, 1] % 4)  # the four long edges of the ribbon stay sharp
    sharp = mesh.attributes.get("sharp_edge") or mesh.attributes.new("sharp_edge", "BOOLEAN", "EDGE")
    sharp.data.foreach_set("value", along)
    mesh.update()


def write_positions(mesh, vertices):
    """Move the mesh's vertices to ``vertices`` (float32, shape (n, 3)) without touching topology."""
    mesh.attributes["position"].data.foreach_set("vector", vertices.ravel())
    mesh.update()


def box(mesh, low, high):
    """A box mesh from corner ``low`` to corner ``high``."""
    (x0, y0, z0), (x1, y1, z1) = low, high
    vertices = [(x, y, z) for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)]
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    mesh.from_pydata(vertices, [], faces)
    mesh.update()
    return mesh


def arrow(mesh, length, radius, head_length, head_radius, segments=16):
    """An arrow along +z from the origin: a shaft and a cone."""
    angles = 2 * np.pi * np.arange(segments) / segments
    ring = np.stack([np.cos(angles), np.sin(angles), np.zeros(segments)], axis=1)
    shaft_top = length - head_length
    vertices = np.vstack([radius * ring, radius * ring + [0, 0, shaft_top],
                          head_radius * ring + [0, 0, shaft_top], [[0, 0, length], [0, 0, 0]]])
    tip, base = 3 * segments, 3 * segments + 1
    faces = []
    for n in range(segments):
        m = (n + 1) % segments
        faces.append((n, m, segments + m, segments + n))
        faces.append((2 * segments + n, 2 * segments + m, tip))
        faces.append((m, n, base))
        faces.append((segments + n, segments + m, 2 * segments + m, 2 * segments + n))
    mesh.from_pydata(vertices.tolist(), [], faces)
    mesh.update()
    return mesh


def uv_sphere(mesh, radius, rings=24, segments=48):
    """A UV sphere mesh of ``radius`` about the origin, smooth shaded."""
    theta = np.linspace(0, np.pi, rings + 1)[1:-1]
    phi = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    ring_points = np.stack([np.outer(np.sin(theta), np.cos(phi)), np.outer(np.sin(theta), np.sin(phi)),
                            np.outer(np.cos(theta), np.ones(segments))], axis=-1).reshape(-1, 3)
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
    mesh.from_pydata(vertices.tolist(), [], faces)
    mesh.polygons.foreach_set("use_smooth", np.ones(len(faces), dtype=bool))
    mesh.update()
    return mesh
