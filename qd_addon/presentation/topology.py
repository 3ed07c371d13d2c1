"""Mesh topology of the belts, as index arrays: the ribbon of the demonstrator and the grid of
the Dirac belts. Built once per shape; per frame only the vertices move."""

from collections.abc import Sequence

import numpy as np

FRONT, BACK, EDGE = 0, 1, 2  # the ribbon's material slots: top face, bottom face, edges


def ribbon_faces(samples: int) -> tuple[np.ndarray, np.ndarray]:
    """Quads of the thin solid ribbon (``core.belt.ribbon_vertices``) and their material slots.

    Vertex 4k + c is corner c at sample k: corners 0 (+b, +n), 1 (-b, +n), 2 (+b, -n),
    3 (-b, -n). The top faces (+n) are FRONT, the bottom ones BACK, the sides and the two
    end caps EDGE. Faces wind outwards.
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


def long_edges(edges: Sequence[Sequence[int]] | np.ndarray) -> np.ndarray:
    """Which of the ribbon's edges (pairs of vertex indices) run along it: the same corner at
    neighbouring samples. These stay sharp under smooth shading."""
    edges = np.asarray(edges).reshape(-1, 2)
    return edges[:, 0] % 4 == edges[:, 1] % 4


def grid_faces(count: int, radial: int, across: int) -> tuple[np.ndarray, np.ndarray]:
    """Quads of ``count`` grids of radial x across vertices (vertex (belt, r, a) at index
    (belt * radial + r) * across + a), and the belt each face belongs to."""
    r, a = np.meshgrid(np.arange(radial - 1), np.arange(across - 1), indexing="ij")
    corner = (r * across + a).ravel()
    one = np.stack([corner, corner + across, corner + across + 1, corner + 1], axis=1)
    faces = np.concatenate([one + belt * radial * across for belt in range(count)])
    return faces, np.repeat(np.arange(count), len(one))


def slab_faces(count: int, radial: int, across: int) -> tuple[np.ndarray, np.ndarray]:
    """Quads of the Dirac belts as thin solids (``core.dirac.slab_points``, the top surface's
    vertices first, then the bottom's) and their material slots: the top faces FRONT, the
    bottom ones BACK (wound the other way), the long sides along each belt's edges EDGE."""
    grid, _ = grid_faces(count, radial, across)
    layer = count * radial * across
    rows = (np.arange(count)[:, None] * radial + np.arange(radial - 1)[None, :]).ravel() * across
    sides = []
    for a, order in ((0, [0, 3, 2, 1]), (across - 1, [0, 1, 2, 3])):  # the -e edge, then the +e edge
        corner = rows + a
        quad = np.stack([corner, corner + across, corner + across + layer, corner + layer], axis=1)
        sides.append(quad[:, order])
    faces = np.vstack([grid, grid[:, ::-1] + layer, *sides])
    materials = np.repeat([FRONT, BACK, EDGE], [len(grid), len(grid), 2 * len(rows)])
    return faces, materials
