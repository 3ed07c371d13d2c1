"""The regulated demonstrator (sections 4.1, 4.3, 5.1; eq. 12, 16-18)."""

import math

import numpy as np
import pytest

from qd_addon.core import Demonstrator, belt, parse_program, quat
from qd_addon.core.demonstrator import angle_between

AXES = ("i", "j", "k", "-i", "-j", "-k")
EPSILON, S_MAX = 0.02, 0.1
TRICK_STEPS = math.ceil(math.pi / S_MAX)


def start_states():
    """Start states: the principal ones (noise free), direct hits on -1 by several paths,
    states a hair off the principal axes near -1 (DESIGN trap 2) and random ones."""
    starts = {"1": Demonstrator()}
    for program in ("i", "j", "k", "-k", "i i", "j j", "k k", "-i -i", "i j k", "i j"):
        demonstrator = Demonstrator()
        demonstrator.run(program)
        starts[program] = demonstrator
    rng = np.random.default_rng(7)
    for n, w in enumerate([[1e-6, 0, math.pi - 1e-3], [0, 1e-9, -(math.pi - 0.05)], [math.pi - 1e-12, 0, 0]]
                          + [rng.normal(size=3) for _ in range(4)]):
        w = np.asarray(w, dtype=float)
        if np.linalg.norm(w) > math.pi:
            w *= (math.pi - 0.1) / np.linalg.norm(w)
        starts[f"w{n}"] = Demonstrator.from_geodesic(w)
    return starts


def hold(demonstrator, axis, steps):
    return [demonstrator.state] + [demonstrator.step(axis) for _ in range(steps)]


def tag_turn(q0, q1):
    """How far the tag turned between two states, 2|log(q0^-1 q1)| (sign-free)."""
    relative = quat.mul(quat.conj(q0), q1)
    return 2 * np.linalg.norm(quat.log(relative if relative[0] >= 0 else -relative))


HELD_RUNS = [(start, axis) for start in start_states() for axis in AXES]


@pytest.fixture(scope="module")
def held():
    """Every start state holding every axis for 400 steps (a 720-degree turn and a belt trick)."""
    runs = {}
    for start, axis in HELD_RUNS:
        demonstrator = start_states()[start]
        runs[start, axis] = hold(demonstrator, axis, 400)
    return runs


def test_no_step_swings_the_geodesic_more_than_s_max(held):
    worst = 0.0
    for states in held.values():
        for a, b in zip(states, states[1:]):
            if min(np.linalg.norm(a.w), np.linalg.norm(b.w)) > math.pi / 2:
                worst = max(worst, angle_between(a.w, b.w))
    assert worst <= S_MAX + 1e-12


def test_twist_never_exceeds_a_full_turn_and_w_stays_the_log_of_q(held):
    for states in held.values():
        for state in states:
            assert np.linalg.norm(state.w) <= math.pi
            np.testing.assert_allclose(quat.exp(state.w), state.q, atol=1e-12)


def test_never_locks_up(held):
    """Holding any axis from any state the tag keeps turning: in 400 steps it loses at most
    two belt tricks' worth of steps (each pass of -1 costs at most pi/s_max steps)."""
    for (start, axis), states in held.items():
        turned = sum(tag_turn(a.q, b.q) for a, b in zip(states, states[1:]))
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
    states = demonstrator.hold("k", 4 * math.pi)
    np.testing.assert_allclose(demonstrator.q, [1, 0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(demonstrator.w, [0, 0, 0], atol=1e-12)
    assert len(states) <= math.ceil(2 * math.pi / EPSILON) + TRICK_STEPS + 1
    assert sum(1 for s in states if np.array_equal(s.q, [-1.0, 0, 0, 0])) >= math.pi / S_MAX - 1
    half = Demonstrator()
    half.hold("-j", math.pi)  # 180 degrees about -j: the -j state
    np.testing.assert_allclose(half.q, [0, 0, -1, 0], atol=1e-12)
    with pytest.raises(ValueError, match="turn"):
        half.hold("k", -1.0)


@pytest.mark.parametrize("first, second, product", [
    ("i", "j", "k"), ("j", "k", "i"), ("k", "i", "j"),
    ("j", "i", "-k"), ("k", "j", "-i"), ("i", "k", "-j"),
])
def test_multiplications_eq2(first, second, product, mathutils):
    demonstrator = Demonstrator()
    demonstrator.multiply(first)
    demonstrator.multiply(second)
    expected = np.concatenate([[0.0], quat.axis_vector(product)])
    np.testing.assert_allclose(demonstrator.q, expected, atol=1e-12)
    reference = mathutils.Quaternion(np.concatenate([[0.0], quat.axis_vector(first)])) @ \
        mathutils.Quaternion(np.concatenate([[0.0], quat.axis_vector(second)]))
    np.testing.assert_allclose(demonstrator.q, tuple(reference), atol=1e-7)


@pytest.mark.parametrize("program", ["i i", "j j", "k k", "i j k", "-i -i"])
def test_hamilton_rules_eq1(program):
    demonstrator = Demonstrator()
    demonstrator.run(program)
    np.testing.assert_allclose(demonstrator.q, [-1, 0, 0, 0], atol=1e-12)


def test_the_belt_at_minus_one_depends_on_the_path():
    """Trap 3: i*i loops back to the fixed end, k*k is straight with a full twist."""
    looped, twisted = Demonstrator(), Demonstrator()
    looped.run("i i")
    twisted.run("k k")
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
    demonstrator.run("k k")
    states = demonstrator.multiply("k")
    np.testing.assert_allclose(demonstrator.q, [0, 0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(demonstrator.w, [0, 0, -math.pi / 2], atol=1e-12)
    # the geodesic turns from +k (the start, at -1) to -k in steps of at most s_max
    first_down = min(n for n, s in enumerate(states) if s.w[2] / np.linalg.norm(s.w) < -1 + 1e-12)
    assert first_down + 1 >= math.pi / S_MAX
    assert all(np.array_equal(s.q, [-1.0, 0, 0, 0]) for s in states[:first_down])


def test_explicit_belt_trick_k_squared_is_minus_k_squared_fig3():
    demonstrator = Demonstrator()
    demonstrator.run("k k")
    states = demonstrator.belt_trick()
    assert len(states) == TRICK_STEPS
    assert all(np.array_equal(s.q, [-1.0, 0, 0, 0]) for s in states)
    np.testing.assert_allclose(demonstrator.w, [0, 0, -math.pi], atol=1e-12)
    other = Demonstrator()
    other.run("-k -k")
    np.testing.assert_allclose(demonstrator.w, other.w, atol=1e-12)


def test_plate_trick_j_to_the_fourth_is_one():
    """Section 3: j^4 = 1 with the belt untwisted at the end, with or without an explicit trick."""
    for explicit in (False, True):
        demonstrator = Demonstrator()
        demonstrator.run("j j")
        if explicit:
            demonstrator.belt_trick()
        demonstrator.run("j j")
        np.testing.assert_allclose(demonstrator.q, [1, 0, 0, 0], atol=1e-12)
        np.testing.assert_allclose(demonstrator.w, [0, 0, 0], atol=1e-12)


def test_explicit_remedy_steers_to_minus_one_and_keeps_the_bound():
    demonstrator = Demonstrator(belt_trick="explicit")
    demonstrator._set(quat.exp([1e-4, 0, 2.5]), [1e-4, 0, 2.5])
    states = hold(demonstrator, "k", 400)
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


def held_in_turn(steps):
    """Hold each axis in turn for 997 steps (passing -1 on the way), from 1."""
    demonstrator = Demonstrator()
    for n in range(steps):
        demonstrator.step(AXES[(n // 997) % 6])
    return demonstrator.state


def test_unit_norm_after_a_million_steps():
    state = held_in_turn(1_000_000)
    assert abs(np.linalg.norm(state.q) - 1.0) <= 1e-12
    np.testing.assert_allclose(quat.exp(state.w), state.q, atol=1e-12)


def test_the_same_inputs_give_bit_identical_states():
    first, second = held_in_turn(50_000), held_in_turn(50_000)
    assert first.q.tobytes() == second.q.tobytes() and first.w.tobytes() == second.w.tobytes()


def test_from_geodesic_snaps_single_precision_pi_to_minus_one():
    w32 = np.float32(math.pi) * np.array([0, 0, 1], dtype=np.float32)
    demonstrator = Demonstrator.from_geodesic(w32)
    assert demonstrator.at_minus_one
    np.testing.assert_allclose(demonstrator.w, [0, 0, math.pi], atol=0)
    with pytest.raises(ValueError, match=r"\|w\| <= pi"):
        Demonstrator.from_geodesic([0, 0, 3.2])


def test_program_parsing():
    assert parse_program(" i  j -k reset ") == ["i", "j", "-k", "reset"]
    with pytest.raises(ValueError, match="'x'.*'2'"):
        parse_program("i x j 2")
    demonstrator = Demonstrator()
    with pytest.raises(ValueError, match="'q'"):
        demonstrator.run("i q")
    np.testing.assert_array_equal(demonstrator.q, [1, 0, 0, 0])  # nothing ran
    states = demonstrator.run("i reset")
    np.testing.assert_array_equal(states[-1].q, [1, 0, 0, 0])


@pytest.mark.parametrize("kwargs, message", [
    ({"epsilon": 0}, "epsilon"), ({"epsilon": -0.1}, "epsilon"), ({"epsilon": float("nan")}, "epsilon"),
    ({"s_max": 0}, "s_max"), ({"s_max": "fast"}, "s_max"), ({"belt_trick": "magic"}, "magic"),
])
def test_bad_settings_raise(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Demonstrator(**kwargs)


def test_unknown_axis_raises():
    demonstrator = Demonstrator()
    with pytest.raises(ValueError, match="'l'"):
        demonstrator.step("l")
    with pytest.raises(ValueError, match="'2'"):
        demonstrator.multiply("2")
