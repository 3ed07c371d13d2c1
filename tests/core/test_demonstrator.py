"""The regulated demonstrator (sections 4.1, 4.3, 5.1; eq. 12, 16-18)."""

import copy
import math
import re

import numpy as np
import pytest

from qd_addon.core import Demonstrator, belt, quat
from qd_addon.core import demonstrator as dm
from qd_addon.core.demonstrator import angle_between
from qd_addon.presentation.program import parse_program, run_program

AXES = ("i", "j", "k", "-i", "-j", "-k")
EPSILON, S_MAX = 0.02, 0.1
TRICK_STEPS = math.ceil(math.pi / S_MAX)


def start_states():
    """Start states: the principal ones (noise free), direct hits on -1 by several paths,
    states a hair off the principal axes near -1 (where a path misses -1 by a rounding error
    and the geodesic's swing is largest) and random ones."""
    starts = {"1": Demonstrator()}
    for program in ("i", "j", "k", "-k", "i i", "j j", "k k", "-i -i", "i j k", "i j"):
        demonstrator = Demonstrator()
        run_program(demonstrator, program)
        starts[program] = demonstrator
    rng = np.random.default_rng(7)
    for n, w in enumerate(
        [[1e-6, 0, math.pi - 1e-3], [0, 1e-9, -(math.pi - 0.05)], [math.pi - 1e-12, 0, 0]]
        + [rng.normal(size=3) for _ in range(4)]
    ):
        w = np.asarray(w, dtype=float)
        if np.linalg.norm(w) > math.pi:
            w *= (math.pi - 0.1) / np.linalg.norm(w)
        starts[f"w{n}"] = Demonstrator.from_geodesic(w)
    return starts


def turned(demonstrator, axis, steps):
    return [demonstrator.state] + [demonstrator.step(axis) for _ in range(steps)]


def tag_turns(q):
    """How far the tag turned between consecutive states (rows of q): 2|log(q0^-1 q1)|, sign-free,
    that is 2 atan2(|v|, |s|) for the relative rotation q0^-1 q1 = (s, v) (eq. 2's product)."""
    a, b = q[:-1], q[1:]
    scalar = np.sum(a * b, axis=1)  # of conj(a) b
    vector = a[:, :1] * b[:, 1:] - b[:, :1] * a[:, 1:] - np.cross(a[:, 1:], b[:, 1:])
    return 2 * np.arctan2(np.linalg.norm(vector, axis=1), np.abs(scalar))


def tag_turn(q0, q1):
    return tag_turns(np.array([q0, q1]))[0]


@pytest.fixture(scope="module")
def held():
    """Every start state holding every axis for 400 steps (a 720-degree turn and a belt trick),
    each run from its own copy of the start states, built once."""
    starts = start_states()
    return {(start, axis): turned(copy.deepcopy(starts[start]), axis, 400) for start in starts for axis in AXES}


def test_no_step_swings_the_geodesic_more_than_s_max(held):
    worst = 0.0
    for states in held.values():
        for a, b in zip(states, states[1:]):
            if min(np.linalg.norm(a.w), np.linalg.norm(b.w)) > math.pi / 2:
                worst = max(worst, angle_between(a.w, b.w))
    assert worst <= S_MAX + 1e-12


def exp_closed_form(w):
    """e^w = (cos|w|, sin|w| w/|w|) for each row of w."""
    angle = np.linalg.norm(w, axis=1, keepdims=True)
    axis = np.divide(w, angle, out=np.zeros_like(w), where=angle > 0)
    return np.hstack([np.cos(angle), np.sin(angle) * axis])


def test_twist_never_exceeds_a_full_turn_and_w_stays_the_log_of_q(held):
    for run, states in held.items():
        w, q = np.array([state.w for state in states]), np.array([state.q for state in states])
        assert np.all(np.linalg.norm(w, axis=1) <= math.pi), run
        np.testing.assert_allclose(exp_closed_form(w), q, atol=1e-12, err_msg=str(run))


def test_never_locks_up(held):
    """Holding any axis from any state the tag keeps turning: in 400 steps it loses at most
    two belt tricks' worth of steps (each pass of -1 costs at most pi/s_max steps)."""
    for (start, axis), states in held.items():
        turned = tag_turns(np.array([state.q for state in states])).sum()
        assert turned >= 2 * EPSILON * (400 - 2 * (TRICK_STEPS + 2)), (start, axis)


def test_every_belt_trick_takes_at_least_pi_over_s_max_steps(held):
    """Holding k from 1: the geodesic goes from +k to -k on the sphere |w| = pi, visibly."""
    states = held["1", "k"]
    directions = [s.w[2] / np.linalg.norm(s.w) for s in states[1:]]
    first_down = min(n for n, d in enumerate(directions) if d < -1 + 1e-12)
    last_up = max(n for n, d in enumerate(directions[:first_down]) if d > 1 - 1e-12)
    assert first_down - last_up >= math.pi / S_MAX
    # the trick passes through i, as figure 4's u(t) = e^{pi t j} k does
    halfway = states[1 + (last_up + first_down) // 2].w
    assert halfway[0] > 0.9 * math.pi and abs(halfway[1]) < 1e-12


def test_holding_k_from_one_untwists_after_720_degrees():
    """Stated bound: the belt is untwisted (|w| <= epsilon) at most ceil(pi/s_max) + 1 steps
    after the 2 pi/epsilon steps that turn the tag 720 degrees: the steps of the belt trick."""
    demonstrator = Demonstrator()
    turned, steps, previous = 0.0, 0, demonstrator.q
    while turned < 4 * math.pi - 1e-9:
        state = demonstrator.step("k")
        turned += tag_turn(previous, state.q)
        previous, steps = state.q, steps + 1
    assert np.linalg.norm(demonstrator.w) <= EPSILON
    assert steps <= math.ceil(2 * math.pi / EPSILON) + TRICK_STEPS + 1
    np.testing.assert_allclose(demonstrator.q, [1, 0, 0, 0], atol=EPSILON)


def test_hold_k_for_720_degrees_untwists_the_belt():
    demonstrator = Demonstrator()
    states = demonstrator.turn("k", 4 * math.pi)
    np.testing.assert_allclose(demonstrator.q, [1, 0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(demonstrator.w, [0, 0, 0], atol=1e-12)
    assert len(states) <= math.ceil(2 * math.pi / EPSILON) + TRICK_STEPS + 1
    assert sum(1 for s in states if np.array_equal(s.q, [-1.0, 0, 0, 0])) >= math.pi / S_MAX - 1
    half = Demonstrator()
    half.turn("-j", math.pi)  # 180 degrees about -j: the -j state
    np.testing.assert_allclose(half.q, [0, 0, -1, 0], atol=1e-12)
    with pytest.raises(ValueError, match="turn"):
        half.turn("k", -1.0)


PRODUCTS = [("i", "j", "k"), ("j", "k", "i"), ("k", "i", "j"), ("j", "i", "-k"), ("k", "j", "-i"), ("i", "k", "-j")]


def multiplied(first, second):
    demonstrator = Demonstrator()
    demonstrator.multiply(first)
    demonstrator.multiply(second)
    return demonstrator.q


@pytest.mark.parametrize("first, second, product", PRODUCTS)
def test_multiplications_eq2(first, second, product):
    expected = np.concatenate([[0.0], quat.axis_vector(product)])
    np.testing.assert_allclose(multiplied(first, second), expected, atol=1e-12)


def test_multiplications_match_mathutils(mathutils):
    for first, second, _ in PRODUCTS:
        reference = mathutils.Quaternion(np.concatenate([[0.0], quat.axis_vector(first)])) @ mathutils.Quaternion(
            np.concatenate([[0.0], quat.axis_vector(second)])
        )
        np.testing.assert_allclose(multiplied(first, second), tuple(reference), atol=1e-7)


@pytest.mark.parametrize("program", ["i i", "j j", "k k", "i j k", "-i -i"])
def test_hamilton_rules_eq1(program):
    demonstrator = Demonstrator()
    run_program(demonstrator, program)
    np.testing.assert_allclose(demonstrator.q, [-1, 0, 0, 0], atol=1e-12)


def test_the_belt_at_minus_one_depends_on_the_path():
    """At -1 the belt is that of the path: i*i loops back to the fixed end, k*k is straight
    with a full twist (q alone cannot tell them apart)."""
    looped, twisted = Demonstrator(), Demonstrator()
    run_program(looped, "i i")
    run_program(twisted, "k k")
    assert looped.at_minus_one and twisted.at_minus_one
    np.testing.assert_allclose(looped.w, [math.pi, 0, 0], atol=1e-12)
    np.testing.assert_allclose(belt.tag_pose(looped.w)[0], [0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(twisted.w, [0, 0, math.pi], atol=1e-12)
    np.testing.assert_allclose(belt.tag_pose(twisted.w)[0], [0, 0, 1], atol=1e-12)
    assert twisted.state.twist == pytest.approx(2 * math.pi)


def test_multiply_steps_are_at_most_epsilon_and_one_per_frame():
    demonstrator = Demonstrator()
    states = demonstrator.multiply("i")
    assert len(states) == math.ceil((math.pi / 2) / EPSILON)
    turns = [tag_turn(a.q, b.q) for a, b in zip([Demonstrator().state] + states, states)]
    assert max(turns) <= 2 * EPSILON + 1e-12


def test_k_cubed_performs_one_belt_trick_and_ends_on_minus_k():
    demonstrator = Demonstrator()
    run_program(demonstrator, "k k")
    states = demonstrator.multiply("k")
    np.testing.assert_allclose(demonstrator.q, [0, 0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(demonstrator.w, [0, 0, -math.pi / 2], atol=1e-12)
    # the geodesic turns from +k (the start, at -1) to -k in steps of at most s_max
    first_down = min(n for n, s in enumerate(states) if s.w[2] / np.linalg.norm(s.w) < -1 + 1e-12)
    assert first_down + 1 >= math.pi / S_MAX
    assert all(np.array_equal(s.q, [-1.0, 0, 0, 0]) for s in states[:first_down])


@pytest.mark.parametrize("axis", ["k", "i", "-j"])
def test_the_automatic_belt_trick_ends_on_the_geodesic_the_turn_goes_on_from(axis):
    """Holding u from -1 = e^{pi u} (u u): the trick slides w from pi u to -pi u exactly, its last
    step shortened, and from there every state is the closed form -e^{t u} = e^{-(pi - t) u},
    its geodesic along -u (no step of a few degrees left over for the turn to finish)."""
    demonstrator = Demonstrator()
    run_program(demonstrator, f"{axis} {axis}")
    states = demonstrator.turn(axis, 2 * math.pi)
    u = np.array(dm._axis(axis))
    sliding = [n for n, s in enumerate(states) if np.array_equal(s.q, [-1.0, 0, 0, 0])]
    last = sliding[-1]
    assert sliding == list(range(last + 1)) and last + 1 >= math.pi / S_MAX
    np.testing.assert_allclose(states[last].w, -math.pi * u, atol=1e-12)
    for state in states[last + 1 :]:
        length = np.linalg.norm(state.w)
        np.testing.assert_allclose(state.w, -length * u, atol=1e-12)
        np.testing.assert_allclose(state.q, -quat.exp((math.pi - length) * u), atol=1e-12)


def test_explicit_belt_trick_k_squared_is_minus_k_squared_fig3():
    demonstrator = Demonstrator()
    run_program(demonstrator, "k k")
    states = demonstrator.belt_trick()
    assert len(states) == TRICK_STEPS
    assert all(np.array_equal(s.q, [-1.0, 0, 0, 0]) for s in states)
    np.testing.assert_allclose(demonstrator.w, [0, 0, -math.pi], atol=1e-12)
    other = Demonstrator()
    run_program(other, "-k -k")
    np.testing.assert_allclose(demonstrator.w, other.w, atol=1e-12)


def test_plate_trick_j_to_the_fourth_is_one():
    """Section 3: j^4 = 1 with the belt untwisted at the end, with or without an explicit trick."""
    for explicit in (False, True):
        demonstrator = Demonstrator()
        run_program(demonstrator, "j j")
        if explicit:
            demonstrator.belt_trick()
        run_program(demonstrator, "j j")
        np.testing.assert_allclose(demonstrator.q, [1, 0, 0, 0], atol=1e-12)
        np.testing.assert_allclose(demonstrator.w, [0, 0, 0], atol=1e-12)


def test_explicit_remedy_steers_to_minus_one_and_keeps_the_bound():
    demonstrator = Demonstrator(belt_trick="explicit")
    demonstrator._set(quat.exp([1e-4, 0, 2.5]), [1e-4, 0, 2.5])
    states = turned(demonstrator, "k", 400)
    assert any(np.array_equal(s.q, [-1.0, 0, 0, 0]) for s in states)
    for a, b in zip(states, states[1:]):
        if min(np.linalg.norm(a.w), np.linalg.norm(b.w)) > math.pi / 2:
            assert angle_between(a.w, b.w) <= S_MAX + 1e-12
    demonstrator.reset()
    demonstrator._set(quat.exp([1e-4, 0, 2.5]), [1e-4, 0, 2.5])
    target = quat.mul(demonstrator.q, [0, 0, 0, 1.0])
    demonstrator.multiply("k")
    np.testing.assert_allclose(demonstrator.q, target, atol=1e-12)


def test_belt_trick_needs_minus_one():
    demonstrator = Demonstrator()
    with pytest.raises(ValueError, match="-1 state"):
        demonstrator.belt_trick()
    demonstrator.multiply("i")
    with pytest.raises(ValueError, match="-1 state"):
        demonstrator.belt_trick()


def test_from_geodesic_snaps_single_precision_pi_to_minus_one():
    w32 = np.float32(math.pi) * np.array([0, 0, 1], dtype=np.float32)
    demonstrator = Demonstrator.from_geodesic(w32)
    assert demonstrator.at_minus_one
    np.testing.assert_allclose(demonstrator.w, [0, 0, math.pi], atol=0)
    with pytest.raises(ValueError, match=r"\|w\| <= pi"):
        Demonstrator.from_geodesic([0, 0, 3.2])


@pytest.mark.parametrize("program", ["i j", "j -i", "-i -j", "i i j j k"])
def test_a_product_a_rounding_from_minus_one_lands_on_it_without_a_belt_trick(program):
    """From a state rounded to single precision (as Blender keys it: i j is k, w = (pi/2 + 4e-8) k),
    multiplying by k lands on -1 with the belt's full twist about k, in the steps the exact state
    takes; the principal log of the product, a rounding past -1, would swing the geodesic to
    the other side of the sphere (section 4.3), a belt trick."""
    exact = Demonstrator()
    run_program(exact, program)
    rounded = Demonstrator.from_geodesic(exact.w.astype(np.float32))
    assert not np.array_equal(rounded.q, exact.q)
    steps = [len(d.multiply("k")) for d in (exact, rounded)]
    assert steps[0] == steps[1] == math.ceil((math.pi / 2) / EPSILON)
    for demonstrator in (exact, rounded):
        assert demonstrator.at_minus_one
        np.testing.assert_allclose(demonstrator.w, [0, 0, math.pi], atol=1e-6)


@pytest.mark.parametrize(("solid", "generator"), [("icosahedron", "vertex5"), ("tetrahedron", "vertex3")])
def test_a_solids_turn_repeated_to_minus_one_leaves_a_full_twist_about_its_axis(solid, generator):
    """A solid's n-fold turn n times from 1 (section 5.2) reaches -1 with the belt twisted a
    full turn about the turn's axis, w = pi u, where the steps led it: the rounding of the
    generators' product decides nothing."""
    from qd_addon.core import binary_groups

    g = binary_groups.generators(solid)[generator]
    axis = g[1:] / np.linalg.norm(g[1:])
    demonstrator = Demonstrator()
    for _ in range(binary_groups.solid(solid).generator_orders[generator]):
        demonstrator.multiply_by(g)
    assert demonstrator.at_minus_one
    np.testing.assert_allclose(demonstrator.w, math.pi * axis, atol=1e-9)


def test_from_state_keeps_the_state_exactly():
    demonstrator = Demonstrator()
    run_program(demonstrator, "i j")
    copy_of = Demonstrator.from_state(demonstrator.state, epsilon=0.05)
    assert copy_of.state == demonstrator.state and copy_of.epsilon == 0.05
    np.testing.assert_array_equal(copy_of.multiply("k")[-1].w, demonstrator.multiply("k")[-1].w)
    with pytest.raises(ValueError, match="is not e\\^w"):
        Demonstrator.from_state(dm.State(np.array([1.0, 0, 0, 0]), np.array([0.0, 0, 1])))
    with pytest.raises(ValueError, match=r"\|w\| <= pi"):
        Demonstrator.from_state(dm.State(np.array([-1.0, 0, 0, 0]), np.array([0.0, 0, 3.2])))


def test_program_parsing():
    assert parse_program(" i  j -k reset ") == ["i", "j", "-k", "reset"]
    with pytest.raises(ValueError, match="'x'.*'2'"):
        parse_program("i x j 2")
    demonstrator = Demonstrator()
    with pytest.raises(ValueError, match="'q'"):
        run_program(demonstrator, "i q")
    np.testing.assert_array_equal(demonstrator.q, [1, 0, 0, 0])  # nothing ran
    states = run_program(demonstrator, "i reset")
    np.testing.assert_array_equal(states[-1].q, [1, 0, 0, 0])


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"epsilon": 0}, "epsilon.*got 0$"),
        ({"epsilon": -0.1}, "epsilon.*got -0.1$"),
        ({"epsilon": float("nan")}, "epsilon.*got nan$"),
        ({"epsilon": float("inf")}, "epsilon.*got inf$"),
        ({"epsilon": 1e-6}, "epsilon.*got 1e-06$"),
        ({"epsilon": 0.6}, "epsilon.*got 0.6$"),
        ({"s_max": 0}, "s_max.*got 0$"),
        ({"s_max": "fast"}, "s_max.*got 'fast'$"),
        ({"s_max": 1e-9}, "s_max.*got 1e-09$"),
        ({"s_max": float("inf")}, "s_max.*got inf$"),
        ({"belt_trick": "magic"}, "'magic'"),
    ],
)
def test_bad_settings_raise_naming_the_value(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Demonstrator(**kwargs)


# --- stated bounds ----------------------------------------------------------------------


def stated_trick_steps(s_max):
    return math.ceil(math.pi / s_max)


def stated_passage_steps(s_max):
    return 3 * math.ceil(math.pi / s_max) + 3


def stated_multiplication_steps(angle, epsilon, s_max):
    return math.ceil(angle / epsilon) + stated_passage_steps(s_max)


def stated_turn_steps(turn, epsilon, s_max):
    passages = math.floor(turn / (4 * math.pi)) + 1
    return math.ceil(turn / (2 * epsilon)) + 1 + passages * stated_passage_steps(s_max)


EXTREMES = [
    (dm.MIN_EPSILON, dm.MIN_S_MAX),
    (dm.MAX_EPSILON, dm.MIN_S_MAX),
    (dm.MIN_EPSILON, 1.0),
    (EPSILON, S_MAX),
    (dm.MAX_EPSILON, 4.0),
]


@pytest.mark.parametrize("epsilon, s_max", EXTREMES)
def test_the_stated_bounds_are_the_closed_forms(epsilon, s_max):
    demonstrator = Demonstrator(epsilon=epsilon, s_max=s_max)
    assert demonstrator.belt_trick_steps() == stated_trick_steps(s_max)
    assert demonstrator.passage_steps() == stated_passage_steps(s_max)
    assert demonstrator.max_steps_for_multiplication("-j") == stated_multiplication_steps(math.pi / 2, epsilon, s_max)
    g = quat.from_axis_angle([1, 2, 3], 5.0)  # |log g| = 2.5
    assert demonstrator.max_steps_for_multiplication(g) == stated_multiplication_steps(2.5, epsilon, s_max)
    for turn in (1e-9, 0.3, 4 * math.pi, 100.0):
        assert demonstrator.max_steps_for_turn(turn) == stated_turn_steps(turn, epsilon, s_max)


def test_the_setting_ranges_end_exactly_at_their_bounds():
    for epsilon in (dm.MIN_EPSILON, dm.MAX_EPSILON):
        assert Demonstrator(epsilon=epsilon).epsilon == epsilon
    assert Demonstrator(s_max=dm.MIN_S_MAX).s_max == dm.MIN_S_MAX
    for kwargs in (
        {"epsilon": math.nextafter(dm.MIN_EPSILON, 0)},
        {"epsilon": math.nextafter(dm.MAX_EPSILON, 1)},
        {"s_max": math.nextafter(dm.MIN_S_MAX, 0)},
    ):
        ((name, value),) = kwargs.items()
        with pytest.raises(ValueError, match=f"{name}.*{value!r}"):
            Demonstrator(**kwargs)
        demonstrator = Demonstrator()
        with pytest.raises(ValueError, match=f"{name}.*{value!r}"):
            setattr(demonstrator, name, value)  # assigned later: refused the same way, nothing changed
        assert (demonstrator.epsilon, demonstrator.s_max) == (EPSILON, S_MAX)


@pytest.mark.parametrize("mode", ["automatic", "explicit"])
def test_a_belt_trick_at_the_smallest_s_max_takes_its_stated_steps(mode):
    demonstrator = Demonstrator(s_max=dm.MIN_S_MAX, belt_trick=mode)
    run_program(demonstrator, "k k")
    states = demonstrator.belt_trick()
    assert len(states) == math.ceil(math.pi / dm.MIN_S_MAX) == 629
    np.testing.assert_allclose(demonstrator.w, [0, 0, -math.pi], atol=1e-12)
    assert max(angle_between(a.w, b.w) for a, b in zip(states, states[1:])) <= dm.MIN_S_MAX + 1e-15


def near_miss_start(delta, before, u, v, **settings):
    """A demonstrator whose tag, turned about u by the exponent ``before``, passes -e^{delta v},
    delta from -1 (through -1 for delta = 0): there the geodesic swings fastest."""
    q0 = quat.mul(-quat.exp(delta * np.asarray(v)), quat.exp(-before * np.asarray(u)))
    return Demonstrator.from_geodesic(quat.log(q0), **settings)


def near_misses(count, seed):
    rng = np.random.default_rng(seed)
    for n in range(count):
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        v = rng.normal(size=3)
        v -= (v @ u) * u if n % 3 else 0.0
        yield (0.0 if n % 5 == 0 else 10 ** rng.uniform(-12, 0)), rng.uniform(0, 1.5), u, v / np.linalg.norm(v), rng


@pytest.mark.parametrize("epsilon, s_max", [(EPSILON, S_MAX), (dm.MAX_EPSILON, S_MAX), (dm.MIN_EPSILON, 1.0)])
@pytest.mark.parametrize("mode", ["automatic", "explicit"])
def test_multiplications_past_minus_one_keep_their_stated_steps(epsilon, s_max, mode):
    settings = dict(epsilon=epsilon, s_max=s_max, belt_trick=mode)
    for delta, before, u, v, rng in near_misses(15, seed=11):
        demonstrator = near_miss_start(delta, before, u, v, **settings)
        g = quat.exp(rng.uniform(before, math.pi) * u)
        target = quat.mul(demonstrator.q, g)
        states = demonstrator.multiply_by(g)
        assert len(states) <= stated_multiplication_steps(np.linalg.norm(quat.log(g)), epsilon, s_max)
        np.testing.assert_allclose(demonstrator.q, target, atol=1e-12)


@pytest.mark.parametrize("mode", ["automatic", "explicit"])
def test_the_worst_multiplication_at_the_smallest_settings_keeps_its_stated_steps(mode):
    """Smallest epsilon and s_max, a path that misses -1 by 1e-4 (many regulated steps) and
    the longest multiplication (by nearly -1); and i from 1, ceil((pi/2)/epsilon) steps."""
    settings = dict(epsilon=dm.MIN_EPSILON, s_max=dm.MIN_S_MAX, belt_trick=mode)
    demonstrator = near_miss_start(1e-4, 0.3, [0, 0, 1], [1, 0, 0], **settings)
    g = quat.exp([0, 0, math.pi - 1e-9])
    target = quat.mul(demonstrator.q, g)
    states = demonstrator.multiply_by(g)
    assert len(states) <= stated_multiplication_steps(math.pi - 1e-9, dm.MIN_EPSILON, dm.MIN_S_MAX)
    assert len(states) > math.ceil(math.pi / dm.MIN_EPSILON)  # the passage cost steps
    np.testing.assert_allclose(demonstrator.q, target, atol=1e-12)
    assert len(Demonstrator(**settings).multiply("i")) == math.ceil((math.pi / 2) / dm.MIN_EPSILON)


@pytest.mark.parametrize("mode", ["automatic", "explicit"])
def test_holds_past_minus_one_keep_their_stated_steps(mode):
    settings = dict(epsilon=dm.MAX_EPSILON, s_max=S_MAX, belt_trick=mode)
    for delta, before, u, v, rng in near_misses(12, seed=12):
        demonstrator = near_miss_start(delta, before, u, v, **settings)
        turn = rng.uniform(0.1, 3.0) * 4 * math.pi
        states = demonstrator.turn(tuple(dm.quat.AXES)[int(rng.integers(6))], turn)
        assert len(states) <= stated_turn_steps(turn, dm.MAX_EPSILON, S_MAX)


def largest_turn_within(max_steps, epsilon, s_max):
    """(the largest turn whose stated bound is at most max_steps, a turn just past it)."""
    low, high = 1e-9, 2 * epsilon * max_steps
    while high - low > 1e-9:
        middle = 0.5 * (low + high)
        low, high = (middle, high) if stated_turn_steps(middle, epsilon, s_max) <= max_steps else (low, middle)
    return low, high


def test_the_longest_hold_allowed_keeps_its_bound_and_the_tag_on_its_great_circle():
    """The longest hold within MAX_STEPS from a generic state, which misses -1 on every
    passage: the tag ends on q0 e^{(turn/2) u} (a hold turns it along that great circle),
    a unit quaternion with w its log after all those steps; a hold just longer is refused
    before any step."""
    turn, too_long = largest_turn_within(dm.MAX_STEPS, EPSILON, S_MAX)
    demonstrator = Demonstrator.from_geodesic([0.4, -1.1, 0.9])
    q0, w0 = demonstrator.q, demonstrator.w
    with pytest.raises(ValueError, match=re.escape(repr(too_long))):
        demonstrator.turn("j", too_long)
    np.testing.assert_array_equal(demonstrator.w, w0)
    states = demonstrator.turn("j", turn)
    assert len(states) <= dm.MAX_STEPS
    np.testing.assert_allclose(demonstrator.q, quat.mul(q0, quat.exp([0, turn / 2, 0])), atol=1e-8)
    assert abs(np.linalg.norm(demonstrator.q) - 1.0) <= 1e-12
    np.testing.assert_allclose(quat.exp(demonstrator.w), demonstrator.q, atol=1e-12)


@pytest.mark.parametrize("turn", [1e4, float("inf"), float("nan"), 0.0, -1.0, 1e-10, "720"])
def test_bad_turns_raise_before_any_step(turn):
    demonstrator = Demonstrator()
    with pytest.raises(ValueError, match=re.escape(repr(turn))):
        demonstrator.turn("k", turn)
    np.testing.assert_array_equal(demonstrator.q, [1, 0, 0, 0])


def test_an_animation_is_at_most_max_steps():
    assert dm.check_total_steps(dm.MAX_STEPS) == dm.MAX_STEPS
    with pytest.raises(ValueError, match=f"{dm.MAX_STEPS + 1} steps"):
        dm.check_total_steps(dm.MAX_STEPS + 1)
    assert (
        Demonstrator(epsilon=dm.MIN_EPSILON, s_max=dm.MIN_S_MAX).max_steps_for_multiplication([-1.0, 0, 0, 1e-12])
        <= dm.MAX_STEPS
    )  # every multiplication fits in an animation


def test_unknown_axis_raises():
    demonstrator = Demonstrator()
    with pytest.raises(ValueError, match="'l'"):
        demonstrator.step("l")
    with pytest.raises(ValueError, match="'2'"):
        demonstrator.multiply("2")


def test_a_state_is_unhashable_as_its_arrays_are():
    """States compare by value (their arrays), so they are not hashable: hash() names State."""
    state = Demonstrator().state
    with pytest.raises(TypeError, match="'State'"):
        hash(state)
