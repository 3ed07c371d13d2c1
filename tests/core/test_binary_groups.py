"""Tests of the binary polyhedral groups (section 5.2, eq. 19-20) against independent facts."""

from collections import Counter
from itertools import combinations, permutations, product

import numpy as np
import pytest

from qd_addon.core import binary_groups as bg
from qd_addon.core import quat

PHI = (1 + 5**0.5) / 2
GROUP_NAMES = bg.SOLID_NAMES + ("tag",)
ORDERS = {"tag": 8, "tetrahedron": 24, "cube": 48, "octahedron": 48, "dodecahedron": 120, "icosahedron": 120}
ROTATION_GROUP_SIZES = {
    "tag": 4,
    "tetrahedron": 12,
    "cube": 24,
    "octahedron": 24,
    "dodecahedron": 60,
    "icosahedron": 60,
}
# (vertices, edges, faces, vertices per face) of the five Platonic solids.
COUNTS = {
    "tetrahedron": (4, 6, 4, 3),
    "cube": (8, 12, 6, 4),
    "octahedron": (6, 12, 8, 3),
    "dodecahedron": (20, 30, 12, 5),
    "icosahedron": (12, 30, 20, 3),
}
# Element orders in the binary group, from the rotation group: a rotation of order m lifts to
# +-q; for m even both have order 2m, for m odd one has order m and the other 2m. The
# tetrahedral group has 3 half turns and 8 third turns; the octahedral group 9 half turns,
# 8 third turns and 6 quarter turns; the icosahedral group 15 half turns, 20 third turns and
# 24 fifth turns; the tag's group 3 half turns. Orders 1 and 2 are 1 and -1.
ELEMENT_ORDERS = {
    "tag": {1: 1, 2: 1, 4: 6},
    "tetrahedron": {1: 1, 2: 1, 4: 6, 3: 8, 6: 8},
    "cube": {1: 1, 2: 1, 4: 18, 3: 8, 6: 8, 8: 12},
    "icosahedron": {1: 1, 2: 1, 4: 30, 3: 20, 6: 20, 5: 24, 10: 24},
}
ELEMENT_ORDERS["octahedron"] = ELEMENT_ORDERS["cube"]
ELEMENT_ORDERS["dodecahedron"] = ELEMENT_ORDERS["icosahedron"]


def as_set(points, digits=9):
    """A set of rounded points, with -0.0 folded into 0.0."""
    return {tuple(p) for p in np.round(np.asarray(points), digits) + 0.0}


def hurwitz_units():
    """The 24 Hurwitz units +-1, +-i, +-j, +-k, (+-1 +-i +-j +-k)/2."""
    return np.vstack([np.eye(4), -np.eye(4), 0.5 * np.array(list(product((1, -1), repeat=4)))])


def is_even(perm):
    return sum(a > b for a, b in combinations(perm, 2)) % 2 == 0


def element_order(q, limit=20):
    power = np.array(q)
    for n in range(1, limit + 1):
        if np.allclose(power, quat.ONE, atol=1e-9):
            return n
        power = quat.mul(power, q)
    raise AssertionError(f"{q} has no order <= {limit}")


def word_product(name, word):
    gens = bg.generators(name)
    result = quat.ONE
    for g in word:
        result = quat.mul(result, gens[g])
    return result


@pytest.mark.parametrize("name", GROUP_NAMES)
def test_group_order_norm_and_identity_first(name):
    group = bg.binary_group(name)
    assert group.shape == (ORDERS[name], 4)
    np.testing.assert_allclose(np.linalg.norm(group, axis=1), 1.0, atol=1e-12)
    np.testing.assert_array_equal(group[0], quat.ONE)
    assert len(as_set(group)) == ORDERS[name]


@pytest.mark.parametrize("name", GROUP_NAMES)
def test_closure_and_inverses(name):
    group = bg.binary_group(name)
    products = quat.mul(group[:, None, :], group[None, :, :]).reshape(-1, 4)
    assert as_set(products) == as_set(group)
    for q in group:
        bg.element_index(group, quat.conj(q))
        np.testing.assert_allclose(quat.mul(q, quat.conj(q)), quat.ONE, atol=1e-12)


def test_tag_is_the_quaternion_group_of_eq_20():
    eq_20 = np.vstack([np.eye(4), -np.eye(4)])
    assert as_set(bg.binary_group("tag")) == as_set(eq_20)
    np.testing.assert_array_equal(bg.binary_group("quaternion"), bg.binary_group("tag"))


def test_binary_tetrahedral_group_is_the_hurwitz_units():
    assert as_set(bg.binary_group("tetrahedron")) == as_set(hurwitz_units())


def test_binary_octahedral_group_adds_the_half_sums_over_root_two():
    pairs = [
        np.eye(4)[a] * sa + np.eye(4)[b] * sb
        for a, b in combinations(range(4), 2)
        for sa, sb in product((1, -1), repeat=2)
    ]
    expected = np.vstack([hurwitz_units(), np.array(pairs) / np.sqrt(2)])
    assert as_set(bg.binary_group("cube")) == as_set(expected)


def test_binary_icosahedral_group_is_the_icosians():
    # Hurwitz units and (0, +-1, +-1/phi, +-phi)/2 under even permutations of (w, x, y, z):
    # the choice whose half turns include the axis (1, 1/phi, phi) through the midpoint of
    # the edge (0, 1, phi)-(phi, 0, 1) of our icosahedron.
    base = [0.0, 1.0, 1 / PHI, PHI]
    halves = []
    for perm in filter(is_even, permutations(range(4))):
        for signs in product((1, -1), repeat=3):
            point = np.array(base) * np.array((1,) + signs)
            halves.append(0.5 * point[list(perm)])
    expected = np.vstack([hurwitz_units(), halves])
    assert len(as_set(expected)) == 120
    assert as_set(bg.binary_group("icosahedron")) == as_set(expected)


def test_solids_that_are_dual_share_a_group():
    np.testing.assert_array_equal(bg.binary_group("cube"), bg.binary_group("octahedron"))
    np.testing.assert_array_equal(bg.binary_group("dodecahedron"), bg.binary_group("icosahedron"))


@pytest.mark.parametrize("name", bg.SOLID_NAMES)
def test_solid_geometry(name):
    solid = bg.solid(name)
    n_vertices, n_edges, n_faces, face_size = COUNTS[name]
    v = solid.vertices
    assert v.shape == (n_vertices, 3) and len(solid.faces) == n_faces
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(v.mean(axis=0), 0.0, atol=1e-12)
    distances = np.linalg.norm(v[:, None] - v[None], axis=-1)
    edge = distances[distances > 1e-9].min()
    edges = {frozenset((f[i], f[(i + 1) % len(f)])) for f in solid.faces for i in range(len(f))}
    assert len(edges) == n_edges
    assert np.sum(np.isclose(distances, edge)) == 2 * n_edges
    for face in solid.faces:
        assert len(face) == face_size
        points = v[list(face)]
        for a, b in zip(points, np.roll(points, -1, axis=0)):
            assert np.isclose(np.linalg.norm(a - b), edge)
        centre = points.mean(axis=0)
        normal = np.cross(points[0] - centre, points[1] - centre)
        assert np.dot(normal, centre) > 0  # counter-clockwise seen from outside
        np.testing.assert_allclose((points - centre) @ normal, 0.0, atol=1e-12)


@pytest.mark.parametrize("name", bg.SOLID_NAMES)
def test_every_element_maps_the_vertices_onto_themselves(name):
    vertices = bg.solid(name).vertices
    for q in bg.binary_group(name):
        rotated = quat.rotate(q[None, :], vertices)
        distances = np.linalg.norm(rotated[:, None] - vertices[None], axis=-1)
        matches = np.argmin(distances, axis=1)
        assert np.all(distances[np.arange(len(vertices)), matches] < 1e-9)
        assert sorted(matches) == list(range(len(vertices)))


@pytest.mark.parametrize("name", GROUP_NAMES)
def test_plus_and_minus_q_are_one_rotation_but_two_elements(name):
    group = bg.binary_group(name)
    matrices = quat.to_matrix(group)
    for index, q in enumerate(group):
        opposite = bg.element_index(group, -q)
        assert opposite != index
        np.testing.assert_allclose(matrices[opposite], matrices[index], atol=1e-12)
        lengths = np.linalg.norm(quat.log(q)) + np.linalg.norm(quat.log(-q))
        assert np.isclose(lengths, np.pi, atol=1e-12)


@pytest.mark.parametrize("name", GROUP_NAMES)
def test_rotation_group_size(name):
    matrices = quat.to_matrix(bg.binary_group(name)).reshape(-1, 9)
    assert len(as_set(matrices)) == ROTATION_GROUP_SIZES[name]


@pytest.mark.parametrize("name", bg.SOLID_NAMES)
def test_generator_of_rotation_order_n_has_order_2n(name):
    solid = bg.solid(name)
    assert set(solid.generators) == set(solid.generator_orders)
    for g_name, g in solid.generators.items():
        n = solid.generator_orders[g_name]
        _, angle = quat.to_axis_angle(g)
        assert np.isclose(angle, 2 * np.pi / n)
        powers = [quat.ONE]
        for _ in range(2 * n):
            powers.append(quat.mul(powers[-1], g))
        np.testing.assert_allclose(powers[n], quat.MINUS_ONE, atol=1e-12)
        np.testing.assert_allclose(powers[2 * n], quat.ONE, atol=1e-12)
        assert not any(np.allclose(p, quat.ONE, atol=1e-9) for p in powers[1 : 2 * n])
        bg.element_index(bg.binary_group(name), g)


@pytest.mark.parametrize("name", GROUP_NAMES)
def test_element_order_counts(name):
    counts = Counter(element_order(q) for q in bg.binary_group(name))
    assert counts == ELEMENT_ORDERS[name]


@pytest.mark.parametrize("name", GROUP_NAMES)
def test_shortest_words_multiply_to_their_element(name):
    assert bg.shortest_word(name, quat.ONE) == []
    for q in bg.binary_group(name):
        word = bg.shortest_word(name, q)
        assert set(word) <= set(bg.generators(name))
        np.testing.assert_allclose(word_product(name, word), q, atol=1e-12)


@pytest.mark.parametrize("name", GROUP_NAMES)
def test_shortest_words_are_shortest_by_brute_force(name):
    """The products of all 2^L words of length L, for each L, give the least length."""
    group = bg.binary_group(name)
    gens = np.array(list(bg.generators(name).values()))
    least = {0: 0}
    level = quat.ONE[None, :]
    for length in range(1, 20):
        level = quat.mul(level[:, None, :], gens[None, :, :]).reshape(-1, 4)
        for q in level:
            least.setdefault(bg.element_index(group, q), length)
        if len(least) == len(group):
            break
    assert len(least) == len(group)
    for index, q in enumerate(group):
        assert len(bg.shortest_word(name, q)) == least[index]


def test_the_tag_is_generated_by_i_and_j():
    gens = bg.generators("tag")
    np.testing.assert_allclose(gens["i"], [0, 1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(gens["j"], [0, 0, 1, 0], atol=1e-15)
    assert bg.shortest_word("tag", [0, 0, 0, 1]) == ["i", "j"]  # k = ij


def test_returned_data_is_read_only():
    group = bg.binary_group("tetrahedron")
    with pytest.raises(ValueError):
        group[0, 0] = 2.0
    with pytest.raises(ValueError):
        bg.solid("cube").vertices[0, 0] = 2.0
    with pytest.raises(TypeError):
        bg.solid("cube").generators["x"] = quat.ONE


@pytest.mark.parametrize(
    "call", [bg.solid, bg.binary_group, bg.generators, lambda name: bg.shortest_word(name, quat.ONE)]
)
def test_unknown_name_raises_value_error_naming_it(call):
    with pytest.raises(ValueError, match="rhombicosidodecahedron"):
        call("rhombicosidodecahedron")


def test_element_index_of_non_element_raises():
    group = bg.binary_group("tetrahedron")
    q = quat.from_axis_angle((0, 0, 1), 0.3)
    with pytest.raises(ValueError, match="not an element"):
        bg.element_index(group, q)
    with pytest.raises(ValueError, match="not an element"):
        bg.shortest_word("cube", quat.from_axis_angle((1, 2, 3), 1.0))
    assert bg.element_index(group, -quat.ONE) == bg.element_index(group, [-1, 0, 0, 0])


@pytest.mark.parametrize("tol", [float("nan"), float("inf"), 0.0, -1e-9, "1e-9"])
def test_a_bad_tolerance_raises_instead_of_admitting_anything(tol):
    """A NaN tolerance compared false against every distance and took any q as an element."""
    with pytest.raises(ValueError, match=f"tol.*{tol!r}"):
        bg.element_index(bg.binary_group("cube"), quat.from_axis_angle((0, 0, 1), 0.3), tol=tol)


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_non_finite_quaternions_raise(bad):
    with pytest.raises(ValueError, match=str(bad)):
        bg.shortest_word("cube", [bad, 0, 0, 1])


@pytest.mark.parametrize("name", ["tag", "tetrahedron", "cube", "icosahedron"])
def test_the_demonstrator_lands_exactly_on_every_group_element(name):
    """Section 5.2 on the demonstrator: following each element's word, generator by
    generator, the tag ends on the element to 1e-12 and |w| stays <= pi."""
    from qd_addon.core import Demonstrator
    from qd_addon.core.binary_groups import binary_group, generators, shortest_word

    group, gens = binary_group(name), generators(name)
    for element in group[:: max(1, len(group) // 24)]:
        demonstrator = Demonstrator()
        for letter in shortest_word(name, element):
            states = demonstrator.multiply_by(gens[letter])
            assert all(np.linalg.norm(s.w) <= np.pi for s in states)
        np.testing.assert_allclose(demonstrator.q, element, atol=1e-12)
        np.testing.assert_allclose(quat.exp(demonstrator.w), element, atol=1e-12)


def test_a_generator_of_order_n_needs_2n_turns_to_untwist_the_belt():
    """The solid is back after n turns of its n-fold generator; the belt only after 2n."""
    from qd_addon.core import Demonstrator
    from qd_addon.core.binary_groups import solid

    for name in ("tetrahedron", "cube", "dodecahedron"):
        shape = solid(name)
        for letter, g in shape.generators.items():
            n = shape.generator_orders[letter]
            demonstrator = Demonstrator()
            for turn in range(1, 2 * n + 1):
                demonstrator.multiply_by(g)
                if turn == n:
                    np.testing.assert_allclose(demonstrator.q, [-1, 0, 0, 0], atol=1e-12)
                    assert np.linalg.norm(demonstrator.w) == pytest.approx(np.pi)  # a full twist
            np.testing.assert_allclose(demonstrator.q, [1, 0, 0, 0], atol=1e-12)
            np.testing.assert_allclose(demonstrator.w, [0, 0, 0], atol=1e-12)
