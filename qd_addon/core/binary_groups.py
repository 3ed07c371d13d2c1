"""Binary polyhedral groups: the unit quaternions covering a solid's symmetries (section 5.2).

The map pi: S^3 -> SO(3), q -> (v -> q v q^-1) (eq. 19) covers every rotation twice, by q
and -q. For an object O, the binary group pi^-1(Symm(O)) is the subgroup of S^3 over the
rotations that map O onto itself. For the paper's rectangular tag it is the quaternion
group {+-1, +-i, +-j, +-k} (eq. 20); the regular solids give the binary tetrahedral (24
elements), octahedral (48; cube and octahedron) and icosahedral (120; dodecahedron and
icosahedron) groups. q and -q are different elements: the same rotation, reached along
the two geodesics (belts) from 1 of lengths |log q| and pi - |log q|.

Each group is the closure under multiplication of two generators e^{(pi/n) u}, the
rotations by 2 pi/n about symmetry axes u of the solid, found breadth first from 1:
element m is g_1 g_2 ... g_r for the shortest word over the generators (no inverses: a
generator of finite order has its inverse among its powers), and elements appear in the
order of that search. ``shortest_word`` returns these words.

Canonical orientation (unit circumradius, centre at the origin, phi the golden ratio):

* tetrahedron: vertices (1,1,1), (1,-1,-1), (-1,1,-1), (-1,-1,1) over sqrt 3; generators
  a 3-fold turn about the vertex (1,1,1) and a 2-fold turn about the edge midpoint axis k;
* cube: vertices (+-1,+-1,+-1) over sqrt 3; octahedron: vertices +-i, +-j, +-k. Both use a
  4-fold turn about k and a 3-fold turn about (1,1,1);
* icosahedron: the cyclic permutations of (0,+-1,+-phi) over sqrt(1 + phi^2);
  dodecahedron (its dual): (+-1,+-1,+-1) and the cyclic permutations of (0,+-phi,+-1/phi),
  over sqrt 3. Both use a 5-fold turn about (0,1,phi) and a 3-fold turn about (1,1,1).

Faces are lists of vertex indices, counter-clockwise seen from outside.
"""

from dataclasses import dataclass
from functools import cache
from itertools import product
from types import MappingProxyType

import numpy as np

from . import quat
from .quat import QuaternionLike

PHI = (1.0 + np.sqrt(5.0)) / 2.0
TAG_NAMES = ("tag", "quaternion")


@dataclass(frozen=True, eq=False)
class RegularSolid:
    """A regular solid and the generators of its binary group.

    ``generators`` maps a name to the unit quaternion e^{(pi/n) u} of a symmetry rotation of
    order n = ``generator_orders[name]`` about the axis u.
    """

    name: str
    vertices: np.ndarray
    faces: tuple[tuple[int, ...], ...]
    generators: MappingProxyType[str, np.ndarray]
    generator_orders: MappingProxyType[str, int]


def _turn(axis, order):
    return quat.from_axis_angle(axis, 2.0 * np.pi / order)


def _unit_rows(points):
    points = np.asarray(points, dtype=float)
    return points / np.linalg.norm(points, axis=1, keepdims=True)


def _cyclic(point):
    """The three cyclic permutations of (x, y, z) for every choice of signs of y and z."""
    x, y, z = point
    triples = [(x, sy * y, sz * z) for sy, sz in product((1, -1), repeat=2)]
    return [t[-shift:] + t[:-shift] for shift in range(3) for t in triples]


def _faces(vertices, face_normals):
    """The faces farthest along each normal, counter-clockwise seen from outside."""
    faces = []
    for normal in face_normals:
        heights = vertices @ normal
        face = np.flatnonzero(heights > heights.max() - 1e-9)
        spokes = vertices[face] - vertices[face].mean(axis=0)
        angles = np.arctan2(spokes @ np.cross(normal, spokes[0]), spokes @ spokes[0])
        faces.append(tuple(int(i) for i in face[np.argsort(angles)]))
    return tuple(faces)


def _vertex_sets():
    tetrahedron = _unit_rows([(1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)])
    cube = _unit_rows(list(product((1, -1), repeat=3)))
    octahedron = np.vstack([np.eye(3), -np.eye(3)])
    icosahedron = _unit_rows(_cyclic((0.0, 1.0, PHI)))
    dodecahedron = _unit_rows(list(product((1, -1), repeat=3)) + _cyclic((0.0, PHI, 1.0 / PHI)))
    return {
        "tetrahedron": (tetrahedron, -tetrahedron),
        "cube": (cube, octahedron),
        "octahedron": (octahedron, cube),
        "dodecahedron": (dodecahedron, icosahedron),
        "icosahedron": (icosahedron, dodecahedron),
    }


_GENERATOR_AXES = {  # solid: {generator name: (axis, rotation order)}
    "tetrahedron": {"vertex3": ((1, 1, 1), 3), "edge2": ((0, 0, 1), 2)},
    "cube": {"face4": ((0, 0, 1), 4), "vertex3": ((1, 1, 1), 3)},
    "octahedron": {"vertex4": ((0, 0, 1), 4), "face3": ((1, 1, 1), 3)},
    "dodecahedron": {"face5": ((0, 1, PHI), 5), "vertex3": ((1, 1, 1), 3)},
    "icosahedron": {"vertex5": ((0, 1, PHI), 5), "face3": ((1, 1, 1), 3)},
}
SOLID_NAMES = tuple(_GENERATOR_AXES)


def _read_only(array):
    array.setflags(write=False)
    return array


@cache
def solid(name: str) -> RegularSolid:
    """The RegularSolid ``name``, one of SOLID_NAMES; ValueError naming an unknown name."""
    if name not in _GENERATOR_AXES:
        raise ValueError(f"unknown solid {name!r}: expected one of {', '.join(SOLID_NAMES)}")
    vertices, face_normals = _vertex_sets()[name]
    axes = _GENERATOR_AXES[name]
    return RegularSolid(
        name=name,
        vertices=_read_only(vertices),
        faces=_faces(vertices, face_normals),
        generators=MappingProxyType({g: _read_only(_turn(a, n)) for g, (a, n) in axes.items()}),
        generator_orders=MappingProxyType({g: n for g, (_, n) in axes.items()}),
    )


def generators(name: str) -> dict[str, np.ndarray]:
    """The generators {name: unit quaternion} of binary_group(name), in search order.

    The tag ("tag" or "quaternion", eq. 20) is generated by the half turns i and j.
    """
    if name in TAG_NAMES:
        return {"i": _turn((1, 0, 0), 2), "j": _turn((0, 1, 0), 2)}
    if name not in _GENERATOR_AXES:
        raise ValueError(f"unknown group {name!r}: expected one of {', '.join(SOLID_NAMES + TAG_NAMES)}")
    return dict(solid(name).generators)


def element_index(group: np.ndarray, q: QuaternionLike, tol: float = 1e-9) -> int:
    """The index of the unit quaternion q in ``group`` (n, 4); ValueError if q is not in it
    (no element within ``tol``, a positive number, in every component)."""
    if isinstance(tol, bool) or not isinstance(tol, (int, float, np.integer, np.floating)) or not 0 < tol < np.inf:
        raise ValueError(f"tol must be a positive finite number, got {tol!r}")
    q = quat.as_quaternion(q)
    if q.shape != (4,):
        raise ValueError(f"expected a single quaternion of shape (4,), got shape {q.shape}")
    distances = np.abs(np.asarray(group) - q).max(axis=-1)
    index = int(np.argmin(distances))
    if distances[index] > tol:
        raise ValueError(
            f"{q.tolist()} is not an element of the group (nearest element at distance {distances[index]:.3g})"
        )
    return index


@cache
def _search(name):
    """Breadth-first closure from 1 under right multiplication: (elements, words)."""
    gens = generators(name)
    elements, words = [quat.ONE], [()]
    done = 0
    while done < len(elements):
        for g_name, g in gens.items():
            candidate = quat.mul(elements[done], g)
            if np.abs(np.asarray(elements) - candidate).max(axis=-1).min() > 1e-9:
                elements.append(candidate)
                words.append(words[done] + (g_name,))
        done += 1
    return _read_only(np.array(elements)), tuple(words)


def binary_group(name: str) -> np.ndarray:
    """pi^-1(Symm(O)) (eq. 19) for a solid or the tag (eq. 20): read-only (n, 4) array.

    Elements are in breadth-first order from 1, so element 0 is 1.
    """
    return _search(name)[0]


def shortest_word(name: str, q: QuaternionLike) -> list[str]:
    """A shortest list of generator names [g1, ..., gr] with q = g1 g2 ... gr; [] for q = 1.

    Words use the generators only (no inverses) and are found breadth first, trying the
    generators in the order of ``generators(name)``. ValueError if q is not in the group.
    """
    elements, words = _search(name)
    return list(words[element_index(elements, q)])
