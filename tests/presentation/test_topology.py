"""Mesh topology of the belts: every vertex used, faces wound outwards, materials per face."""

import numpy as np
import pytest

from qd_addon.core.belt import ribbon_vertices
from qd_addon.presentation import topology


@pytest.mark.parametrize("samples", [2, 3, 17])
def test_the_ribbon_is_a_closed_solid_wound_outwards(samples):
    faces, materials = topology.ribbon_faces(samples)
    assert faces.shape == (4 * (samples - 1) + 2, 4) and sorted(set(faces.ravel())) == list(range(4 * samples))
    edges = {}
    for face in faces:  # a closed, consistently wound surface uses each directed edge once
        for a, b in zip(face, np.roll(face, -1)):
            edges[(a, b)] = edges.get((a, b), 0) + 1
    assert set(edges.values()) == {1} and all((b, a) in edges for a, b in edges)
    vertices = ribbon_vertices((0.0, 0.0, 0.0), samples, half_width=0.1, thickness=0.02, length=1.0)
    centre = vertices.mean(axis=0)
    for face in faces:  # the straight belt is a box: each face's normal points away from its centre
        corners = vertices[face]
        normal = np.cross(corners[1] - corners[0], corners[2] - corners[0])
        assert normal @ (corners.mean(axis=0) - centre) > 0
    assert np.bincount(materials).tolist() == [samples - 1, samples - 1, 2 * (samples - 1) + 2]


def test_the_top_faces_face_plus_n_and_the_long_edges_are_found():
    faces, materials = topology.ribbon_faces(4)
    vertices = ribbon_vertices((0.0, 0.0, 0.0), 4, half_width=0.1, thickness=0.02, length=1.0)
    top = vertices[faces[materials == topology.FRONT]]
    bottom = vertices[faces[materials == topology.BACK]]
    assert top[..., 1].min() > bottom[..., 1].max()  # the untwisted belt's normal is +j
    assert topology.long_edges([[0, 4], [4, 8], [0, 1], [2, 3], [1, 5]]).tolist() == [True, True, False, False, True]


def test_grid_faces_cover_each_belt_in_order():
    faces, belt_of_face = topology.grid_faces(count=2, radial=3, across=2)
    assert faces.tolist() == [[0, 2, 3, 1], [2, 4, 5, 3], [6, 8, 9, 7], [8, 10, 11, 9]]
    assert belt_of_face.tolist() == [0, 0, 1, 1]


def test_slab_faces_two_faces_and_sides():
    """Top faces wind along +n (d x e), bottom faces the other way, sides close the long edges."""
    from qd_addon.core import dirac

    count, radial, across = 2, 5, 3
    faces, slots = topology.slab_faces(count, radial, across)
    points = dirac.slab_points(count, 0.05, 0.01, 0.3, radial, across).reshape(-1, 3)
    quads = points[faces]
    normals = np.cross(quads[:, 1] - quads[:, 0], quads[:, 3] - quads[:, 0])
    belt = (faces[:, 0] % (count * radial * across)) // (radial * across)
    n = dirac.belt_normals(count)[belt]
    along = np.einsum("fk,fk->f", normals, n)
    assert np.all(along[slots == topology.FRONT] > 0) and np.all(along[slots == topology.BACK] < 0)
    assert (
        np.count_nonzero(slots == topology.FRONT)
        == np.count_nonzero(slots == topology.BACK)
        == count * (radial - 1) * (across - 1)
    )
    assert np.count_nonzero(slots == topology.EDGE) == 2 * count * (radial - 1)
    centre = quads.mean(axis=1)
    spine = dirac.belt_points(count, 0.05, 0.3, radial, across).mean(axis=2).reshape(-1, 3)  # each row's middle
    outward = np.einsum("fk,fk->f", normals, centre - spine[(faces[:, 0] % (count * radial * across)) // across])
    assert np.all(outward[slots == topology.EDGE] > 0)  # the sides wind outwards
    # every edge of the solid is shared by exactly two faces, except the ends on the spheres
    edges = np.sort(np.stack([faces, np.roll(faces, -1, axis=1)], axis=-1).reshape(-1, 2), axis=1)
    _, uses = np.unique(edges, axis=0, return_counts=True)
    assert set(uses) <= {1, 2}
