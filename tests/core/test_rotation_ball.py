"""The rotation ball (core.rotation_ball): points and jumps against closed forms, the parity of
random loops against their lift (core.lift), the surface, and bad input."""

import math

import numpy as np
import pytest

from qd_addon.core import Demonstrator, lift, quat, rotation_ball

PI = math.pi


def turns(axis, angles):
    """e^{(theta/2) u}: the rotations by each theta about the unit ``axis``, as quaternions."""
    angles = np.asarray(angles, dtype=float)[:, None]
    return np.concatenate([np.cos(angles / 2), np.sin(angles / 2) * np.asarray(axis, dtype=float)], axis=1)


def wrapped(angles):
    """Each angle brought into (-pi, pi] by whole turns: where a turn about one axis stands on it."""
    return PI - np.mod(PI - np.asarray(angles, dtype=float), 2 * PI)


def rodrigues(points):
    """The rotation matrices of ball points p = theta n (Rodrigues' formula), from nothing of qd's."""
    matrices = []
    for p in points:
        theta = np.linalg.norm(p)
        if theta == 0.0:
            matrices.append(np.eye(3))
            continue
        x, y, z = p / theta
        cross = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
        matrices.append(np.eye(3) + math.sin(theta) * cross + (1 - math.cos(theta)) * cross @ cross)
    return np.array(matrices)


def unit(vector):
    vector = np.asarray(vector, dtype=float)
    return vector / np.linalg.norm(vector)


AXES = [(0.0, 0.0, 1.0), (1.0, 0.0, 0.0), unit([0.3, -0.5, 0.81]), unit([-1.0, 2.0, 0.5])]


@pytest.mark.parametrize("axis", AXES)
@pytest.mark.parametrize(
    "angles", [np.linspace(0, 4 * PI, 90), np.linspace(0, 2 * PI, 46), -np.linspace(0, 3.5 * PI, 73)]
)
def test_turns_about_one_axis_are_the_closed_form(axis, angles):
    """A turn by theta about u is the point wrapped(theta) u; it jumps where theta passes an odd
    multiple of pi, leaving at +pi u when theta grows and at -pi u when it shrinks."""
    found = rotation_ball.path(turns(axis, angles))
    np.testing.assert_allclose(found.points, wrapped(angles)[:, None] * np.asarray(axis), atol=1e-12)
    passed = np.floor((np.abs(angles) + PI) / (2 * PI))
    expected = np.flatnonzero(np.diff(passed) > 0) + 1
    assert found.crossings.tolist() == expected.tolist()
    np.testing.assert_allclose(found.exits, np.sign(angles[-1]) * PI * np.tile(axis, (len(expected), 1)), atol=1e-12)
    assert np.linalg.norm(found.points, axis=1).max() <= PI + 4e-16


def test_the_points_turn_space_as_the_quaternions_do_and_ignore_their_signs():
    rng = np.random.default_rng(11)
    q = quat.normalize(rng.normal(size=(400, 4)))
    found = rotation_ball.path(q)
    np.testing.assert_allclose(rodrigues(found.points), quat.to_matrix(q), atol=1e-12)
    flipped = rotation_ball.path(q * np.where(rng.random(400) < 0.5, -1.0, 1.0)[:, None])
    for name in ("points", "crossings", "exits", "representatives"):
        np.testing.assert_array_equal(getattr(flipped, name), getattr(found, name))


def random_loop(rng, steps=150, step=0.25, home=1.0):
    """A random walk of rotations from 1 in small turns, its lift closed by the geodesic to ``home``
    (+1 or -1) in turns of at most 0.05 rad: a loop of rotations from the identity. The lift."""
    q = [quat.ONE]
    for _ in range(steps):
        turn = quat.from_axis_angle(rng.normal(size=3), rng.uniform(0, step))
        q.append(quat.mul(q[-1], turn))
    end = np.array(q[-1])
    target = home * quat.ONE
    angle = math.acos(float(np.clip(end @ target, -1, 1)))
    count = max(2, math.ceil(2 * angle / 0.05))
    for s in np.linspace(0, 1, count)[1:]:  # slerp on S^3 to the target
        q.append((math.sin((1 - s) * angle) * end + math.sin(s * angle) * target) / math.sin(angle))
    return np.array(q)


@pytest.mark.parametrize("seed", range(40))
def test_a_random_loop_jumps_an_odd_number_of_times_exactly_when_its_lift_ends_at_minus_one(seed):
    rng = np.random.default_rng(seed)
    home = -1.0 if seed % 2 else 1.0
    loop = random_loop(rng, home=home)
    np.testing.assert_allclose(loop[-1], home * quat.ONE, atol=1e-12)
    signs = np.where(rng.random(len(loop)) < 0.5, -1.0, 1.0)  # as rotations: either sign
    found = rotation_ball.path(loop * signs[:, None])
    assert (len(found.crossings) % 2 == 1) == (home < 0) and found.contractible == (home > 0)
    lifted = lift.continuous(loop)
    assert np.abs(lifted[:, 0]).min() > 10 * rotation_ball.SURFACE  # no sample on the surface: a clean reference
    sides = np.sign(lifted[:, 0])
    assert found.crossings.tolist() == (np.flatnonzero(sides[1:] != sides[:-1]) + 1).tolist()


@pytest.mark.parametrize("seed", range(10))
def test_between_jumps_the_path_is_continuous_and_at_a_jump_it_comes_back_at_the_antipode(seed):
    """A turn of d moves a point at most (pi/2) d (theta / (2 sin(theta/2)) <= pi/2); at a
    crossing the antipode of the point after is as close to the point before, and the exit lies
    between them."""
    rng = np.random.default_rng(100 + seed)
    loop = random_loop(rng, steps=300, step=0.3, home=rng.choice([-1.0, 1.0]))
    found = rotation_ball.path(loop)
    relative = quat.mul(quat.conj(loop[:-1]), loop[1:])
    bound = 0.5 * PI * 2 * np.arctan2(np.linalg.norm(relative[:, 1:], axis=1), np.abs(relative[:, 0])) + 1e-12
    steps = np.linalg.norm(np.diff(found.points, axis=0), axis=1)
    jumps = found.crossings - 1
    keep = np.ones(len(steps), dtype=bool)
    keep[jumps] = False
    assert (steps[keep] <= bound[keep]).all()
    before, after = found.points[found.crossings - 1], found.points[found.crossings]
    assert (np.linalg.norm(before + after, axis=1) <= bound[jumps]).all()
    assert (np.linalg.norm(found.exits - before, axis=1) <= bound[jumps]).all()
    assert (np.linalg.norm(-found.exits - after, axis=1) <= bound[jumps]).all()
    np.testing.assert_allclose(np.linalg.norm(found.exits, axis=1), PI, rtol=1e-15)


def test_the_demonstrators_programs_jump_as_their_loops_shrink():
    """k k is a turn of 360 degrees: one jump, q = -1; k k k k of 720: two, q = 1 (section 3),
    through q = k and q = -1 as the regulated demonstrator reaches them; i j -k (section 2.2):
    i and k are half turns, on the surface."""
    for program, jumps, end in (("k k", 1, -1.0), ("k k k k", 2, 1.0), ("i j -k", 0, 1.0), ("i i j j", 2, 1.0)):
        demonstrator = Demonstrator()
        states = [demonstrator.state]
        for axis in program.split():
            states += demonstrator.multiply(axis)
        q = np.array([state.q for state in states])
        np.testing.assert_allclose(q[-1], end * quat.ONE, atol=1e-9)
        assert len(rotation_ball.path(q).crossings) == jumps, program


# i j = k exactly; IEEE's negative zero; cos(pi/2) = 6e-17; -4e-8, e^w of w = pi/2 keyed in single
# precision (as Blender's F-curves hold it)
SURFACE_ZEROS = [0.0, -0.0, math.cos(PI / 2), math.cos(float(np.float32(PI / 2)))]


@pytest.mark.parametrize("zero", SURFACE_ZEROS)
def test_a_path_that_touches_the_surface_and_turns_back_does_not_jump(zero):
    """1 to k (a half turn about k) and back: no jump, the touch drawn on the side it came from,
    whatever the sign of the zero real part there."""
    going = turns((0, 0, 1), np.linspace(0, PI, 20)[:-1])
    touch = np.array([[zero, 0.0, 0.0, 1.0]])
    found = rotation_ball.path(np.concatenate([going, touch, going[::-1]]))
    assert found.crossings.size == 0
    np.testing.assert_allclose(found.points[19], [0.0, 0.0, PI], atol=4 * rotation_ball.SURFACE)
    back = rotation_ball.path(np.concatenate([turns((0, 0, 1), -np.linspace(0, PI, 20)[:-1]), -touch]))
    assert back.crossings.size == 0
    np.testing.assert_allclose(back.points[-1], [0.0, 0.0, -PI], atol=4 * rotation_ball.SURFACE)


@pytest.mark.parametrize("zero", SURFACE_ZEROS)
def test_a_path_that_crosses_at_an_exact_zero_jumps_once_as_it_leaves(zero):
    """k k through q0 = 0 exactly: the sample on the surface keeps the side it came from (+pi k),
    the jump is to the next sample, at -pi k."""
    going = turns((0, 0, 1), np.linspace(0, PI, 20)[:-1])
    touch = np.array([[zero, 0.0, 0.0, 1.0]])
    leaving = turns((0, 0, 1), np.linspace(PI, 2 * PI, 20)[1:])
    found = rotation_ball.path(np.concatenate([going, touch, leaving]))
    assert found.crossings.tolist() == [20]
    np.testing.assert_allclose(found.points[19], [0.0, 0.0, PI], atol=4 * rotation_ball.SURFACE)
    np.testing.assert_allclose(found.exits, [[0.0, 0.0, PI]], atol=0)
    np.testing.assert_allclose(found.points[20], [0, 0, -PI + PI / 19], atol=1e-12)


def surface_run(t):
    """Half turns about the axes (cos t, sin t, 0): the surface, from i towards j."""
    t = np.asarray(t, dtype=float)
    return np.stack([0 * t, np.cos(t), np.sin(t), 0 * t], axis=1)


def test_a_path_along_the_surface_does_not_jump_until_it_leaves_on_the_other_side():
    """1 to i, along the surface to j, then in to 1 (no jump: the loop shrinks) or on to -1 (one
    jump, where it leaves the surface through -pi j: the loop cannot shrink)."""
    into = turns((1, 0, 0), np.linspace(0, PI, 15))
    along = surface_run(np.linspace(0, PI / 2, 30)[1:])
    a = np.linspace(0, PI / 2, 15)[1:, None]
    inwards = np.concatenate([np.sin(a), 0 * a, np.cos(a), 0 * a], axis=1)  # from j to 1
    found = rotation_ball.path(np.concatenate([into, along, inwards]))
    assert found.crossings.size == 0
    np.testing.assert_allclose(found.points[14:44], PI * surface_run(np.linspace(0, PI / 2, 30))[:, 1:], atol=1e-12)
    through = rotation_ball.path(np.concatenate([into, along, inwards * [-1, 1, 1, 1]]))  # from j to -1
    assert through.crossings.tolist() == [44]
    np.testing.assert_allclose(through.exits, [[0, PI, 0]], atol=1e-12)
    np.testing.assert_allclose(through.points[44], [0, -(PI - PI / 14), 0], atol=1e-12)  # in from -pi j


def test_a_path_along_the_surface_to_the_antipode_of_where_it_reached_it_does_not_jump():
    """1 to i, along half a great circle of the surface to -i (the same rotation as i: the
    surface part is a loop that cannot shrink by itself), then in to 1: no jump, and the lift
    ends at 1, so the whole loop shrinks."""
    into = turns((1, 0, 0), np.linspace(0, PI, 15))
    along = surface_run(np.linspace(0, PI, 40)[1:])
    a = np.linspace(0, PI / 2, 15)[1:, None]
    inwards = np.concatenate([np.sin(a), -np.cos(a), 0 * a, 0 * a], axis=1)  # from -i to 1
    loop = np.concatenate([into, along, inwards])
    found = rotation_ball.path(loop)
    assert found.crossings.size == 0 and lift.continuous(loop)[-1, 0] > 0
    np.testing.assert_allclose(found.points[53], [-PI, 0, 0], atol=1e-12)


def test_noise_on_the_surface_is_no_jump_and_a_crossing_in_the_band_jumps_where_it_leaves_it():
    along = surface_run(np.linspace(0, PI / 2, 31))
    along[:, 0] = 1e-17 * (-1.0) ** np.arange(31)  # rounding on either side of the surface
    into = turns((1, 0, 0), np.linspace(0, PI, 15)[:-1])
    found = rotation_ball.path(np.concatenate([into, quat.normalize(along)]))
    assert found.crossings.size == 0
    band = 0.5 * rotation_ball.SURFACE
    near = quat.normalize([[band, 0, 0, 1], [-band, 0, 0, 1], [-0.1, 0, 0, 1]])
    crossing = rotation_ball.path(np.concatenate([turns((0, 0, 1), np.linspace(0, 3.0, 10)), near]))
    assert crossing.crossings.tolist() == [12]  # leaving the band on the far side, not inside it
    np.testing.assert_allclose(crossing.exits, [[0, 0, PI]], atol=1e-12)
    beyond = quat.normalize([[3 * rotation_ball.SURFACE, 0, 0, 1], [-3 * rotation_ball.SURFACE, 0, 0, 1]])
    outside = rotation_ball.path(np.concatenate([turns((0, 0, 1), np.linspace(0, 3.0, 10)), beyond]))
    assert outside.crossings.tolist() == [11]
    np.testing.assert_allclose(outside.exits, [[0, 0, PI]], atol=1e-12)


def test_a_path_that_starts_on_the_surface_takes_the_side_it_leaves_by():
    a = np.linspace(0, PI / 2, 12)[:, None]
    towards_one = np.concatenate([np.sin(a), 0 * a, 0 * a, np.cos(a)], axis=1)  # k to 1
    found = rotation_ball.path(towards_one)
    assert found.crossings.size == 0 and found.points[0].tolist() == [0.0, 0.0, PI]
    towards_minus_one = towards_one * [-1, 1, 1, 1]  # k to -1: the same rotations, from -pi k
    found = rotation_ball.path(towards_minus_one)
    assert found.crossings.size == 0 and found.points[0].tolist() == [0.0, 0.0, -PI]
    still = rotation_ball.path([[0.0, 0.0, 1.0, 0.0]] * 3)  # on the surface throughout: as given
    assert still.crossings.size == 0 and still.points.tolist() == [[0.0, PI, 0.0]] * 3


def test_the_pieces_end_at_each_exit_and_begin_at_its_antipode():
    found = rotation_ball.path(turns((0, 0, 1), np.linspace(0, 4 * PI, 90)))
    pieces = found.pieces()
    assert len(pieces) == 3 and sum(map(len, pieces)) == 90 + 4
    np.testing.assert_allclose(pieces[0][[0, -1]], [[0, 0, 0], [0, 0, PI]], atol=1e-12)
    np.testing.assert_allclose(pieces[1][[0, -1]], [[0, 0, -PI], [0, 0, PI]], atol=1e-12)
    np.testing.assert_allclose(pieces[2][[0, -1]], [[0, 0, -PI], [0, 0, 0]], atol=1e-12)
    (whole,) = rotation_ball.path([quat.ONE]).pieces()
    assert whole.tolist() == [[0.0, 0.0, 0.0]]


@pytest.mark.parametrize(
    "quaternions, named",
    [
        ([[1, 0, 0, 0], [2.0, 0, 0, 0]], "quaternion 1 is not a unit quaternion: [2.0, 0.0, 0.0, 0.0]"),
        ([[1, 0, 0, 0], [0, 0, 0, 0.99]], "quaternion 1 is not a unit quaternion: [0.0, 0.0, 0.0, 0.99] (length 0.99)"),
        ([[1, 0, 0, 0], [0, 0, 0, 0]], "quaternion 1 is no rotation: [0.0, 0.0, 0.0, 0.0]"),
        ([[1, 0, 0, 0], [math.nan, 0, 0, 1]], "quaternion 1 is no rotation: [nan, 0.0, 0.0, 1.0]"),
        ([[math.inf, 0, 0, 0]], "quaternion 0 is no rotation: [inf, 0.0, 0.0, 0.0]"),
        ([1, 0, 0, 0], "got shape (4,)"),
        ([[1, 0, 0]], "got shape (1, 3)"),
        ([], "got shape (0,)"),
        ("k k", "expected a sequence of quaternions (n, 4), got 'k k'"),
    ],
)
def test_bad_input_is_a_value_error_naming_it(quaternions, named):
    with pytest.raises(ValueError) as raised:
        rotation_ball.path(quaternions)
    assert named in str(raised.value)
