"""The simulated quaternion demonstrator (sections 4.1, 4.3 and 5.1 of the paper).

The state is the tag's unit quaternion q together with the belt's geodesic w, a pure
quaternion with |w| <= pi and e^w = q. Carrying w, not only q, is what lets a direct hit on
-1 keep its meaning: at q = -1 every w with |w| = pi is a valid belt (i*i leaves the belt
looping back to the fixed end, k*k leaves it straight with a full twist), and a belt trick
is w travelling across that sphere from pi*d to -pi*d while the tag stays at -1.

Holding a key turns the tag by q1 = q0 e^{lambda epsilon u} (eq. 12 and 18). The scale
lambda in (0, 1] bounds the swing of the geodesic, measured as the paper does by the
distance between the equator points of the two geodesics (eq. 16-17): for geodesics longer
than pi/2 that is the angle between w0 and w1. Eq. 17 computes lambda once from a linear
estimate, which does not bound the swing near -1; here lambda is found by bisection, so the
bound holds by construction. Where the path passes through -1 exactly (floating point has
no noise to make it miss, contrary to section 4.3's second remedy) the swing is
discontinuous; the tag then stops at -1 and the geodesic slides across the sphere of
geodesics to -1 in steps of s_max, which is the belt trick, animated; the last step is
shortened so that the trick ends on the geodesic the turn goes on from (pi times -u for
the key u held), before the tag turns again.

The arithmetic runs on plain floats (numpy's per-call cost would dominate a 4-component
step); ``quat`` is the vectorized reference the tests hold it to.

Every operation has a stated bound on its steps, checked before any work:
``belt_trick_steps``, ``max_steps_for_multiplication`` and ``max_steps_for_turn``, which the
ranges of epsilon and s_max (MIN_EPSILON, MAX_EPSILON, MIN_S_MAX) keep finite and small, and
MAX_STEPS for one animation. Input that would exceed them is a ValueError naming it.

Two remedies of section 4.3 are offered: ``belt_trick="automatic"`` (the second remedy,
regulated as above) and ``belt_trick="explicit"`` (the first remedy: when the path would
swing the belt faster than s_max, the demonstrator takes control, turns the tag on along
its own geodesic to -1, performs the belt trick there and hands control back).
"""

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any, Protocol, Self

import numpy as np

from . import quat
from .quat import QuaternionLike, VectorLike

BELT_TRICK_MODES = ("automatic", "explicit")

_ONE = (1.0, 0.0, 0.0, 0.0)
_MINUS_ONE = (-1.0, 0.0, 0.0, 0.0)
_K = (0.0, 0.0, 1.0)
_PI_BELOW = math.pi * (1.0 - 2.0**-50)  # |w| for q = -1: no norm algorithm rounds it past pi
_BISECTIONS = 60
_FULL_SWING = 0.95  # a regulated step swings the geodesic by 0.95 s_max to s_max
_SNAP_DISTANCE = 1e-6

#: The range of ``epsilon``. A multiplication by i, j or k takes ceil((pi/2)/epsilon)
#: steps when it does not pass -1, so the minimum keeps it to 3142 (about 2 minutes at
#: 24 fps); at the maximum a step turns the tag by 1 radian, and ``turn`` measures the turn
#: of each step, which must stay below pi.
MIN_EPSILON, MAX_EPSILON = 0.0005, 0.5
#: The smallest ``s_max``: a belt trick takes ceil(pi/s_max) steps, 629 at the minimum.
#: There is no upper bound: from pi on no swing is regulated (no two directions are more
#: than pi apart).
MIN_S_MAX = 0.005
#: The most steps (frames) of one animation, about 69 minutes at 24 fps. An operation whose
#: stated bound exceeds it is refused before any work; ``check_total_steps`` does the same
#: for an animation made of several operations.
MAX_STEPS = 100_000
#: ``turn`` stops once the tag has turned to within this many radians of the asked turn
#: (each step's turn is measured from the states, to about 1e-16 radians).
TURN_TOLERANCE = 1e-9


@dataclass(frozen=True, eq=False)
class State:
    """One state of the demonstrator: the tag's quaternion q and the belt's geodesic w."""

    q: np.ndarray
    w: np.ndarray

    @property
    def twist(self) -> float:
        """The belt's twist in radians: the rotation angle 2|w| from the fixed end to the tag."""
        return 2.0 * float(np.linalg.norm(self.w))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, State) and np.array_equal(self.q, other.q) and np.array_equal(self.w, other.w)

    __hash__ = None  # type: ignore[assignment]  # unhashable: the stubs type object.__hash__ as a method


# --- scalar arithmetic on tuples -----------------------------------------------------------


def _length(v):
    return math.hypot(*v)


def _scaled(v, factor):
    return tuple(factor * c for c in v)


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def angle_between(a: VectorLike, b: VectorLike) -> float:
    """The angle between two 3-vectors, accurate near 0 and pi."""
    ax, ay, az = a
    bx, by, bz = b
    cross = math.hypot(ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx)
    return math.atan2(cross, ax * bx + ay * by + az * bz)


def _log(q, direction_at_minus_one):
    sin_half = _length(q[1:])
    if sin_half == 0.0:
        return (0.0, 0.0, 0.0) if q[0] > 0 else _scaled(direction_at_minus_one, math.pi)
    return _scaled(q[1:], math.atan2(sin_half, q[0]) / sin_half)


def _normalized(q):
    return _scaled(q, 1.0 / math.sqrt(sum(c * c for c in q)))


def equator_distance(w0: VectorLike, w1: VectorLike) -> float:
    """The swing of the geodesic from w0 to w1 (section 4.3, Gamma_d).

    For geodesics that reach the equator of S^3 (|w| > pi/2) this is the distance of their
    equator points, the angle between w0 and w1; shorter geodesics do not swing the belt
    noticeably and count 0.
    """
    if max(_length(w0), _length(w1)) <= math.pi / 2:
        return 0.0
    return angle_between(w0, w1)


def default_belt_trick_axis(d: VectorLike) -> tuple[float, float, float]:
    """The unit vector perpendicular to d that a belt trick at -1 passes through.

    Figure 4: the trick from pi*k to -pi*k passes through i (u(t) = e^{pi t j} k, eq. 9).
    In general: the principal axis least aligned with d, made perpendicular to it.
    """
    d = tuple(float(c) for c in d)
    axis = min(range(3), key=lambda n: abs(d[n]))
    e = tuple(1.0 if n == axis else 0.0 for n in range(3))
    p = tuple(ec - d[axis] * dc for ec, dc in zip(e, d))
    return _scaled(p, 1.0 / _length(p))


def _number(name, value, low, high=math.inf):
    """``value`` as a float; ValueError naming it unless it is a finite number in [low, high]."""
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float, np.integer, np.floating))
        or not (math.isfinite(value) and low <= value <= high)
    ):
        bounds = f"at least {low:g}" if high == math.inf else f"in [{low:g}, {high:g}]"
        raise ValueError(f"{name} must be a finite number {bounds}, got {value!r}")
    return float(value)


def check_total_steps(steps: int, what: str = "the animation") -> int:
    """``steps`` as an int; ValueError naming it when it exceeds MAX_STEPS (one animation's cap).

    For callers that add up the stated bounds of several operations before doing any.
    """
    if steps > MAX_STEPS:
        raise ValueError(
            f"{what} could take up to {steps} steps, more than the {MAX_STEPS} steps (frames) an animation may have"
        )
    return int(steps)


class StepBounded(Protocol):
    """What ``Demonstrator.check_steps`` adds up: anything that states a bound on its steps,
    such as a move of ``presentation.program``."""

    def max_steps(self, demonstrator: "Demonstrator") -> int: ...


def _axis(axis):
    return tuple(float(c) for c in quat.axis_vector(axis))


class Demonstrator:
    """The quaternion demonstrator: a tag turned by i, j and k, and its regulated belt.

    ``epsilon`` is the step of eq. 12 (radians of the quaternion exponent, so a step turns
    the tag by 2*epsilon), ``s_max`` bounds the swing of the geodesic per step (eq. 17).
    ValueError unless MIN_EPSILON <= epsilon <= MAX_EPSILON and s_max >= MIN_S_MAX (when
    constructed or assigned later): these keep every operation within its stated number of steps (``belt_trick_steps``,
    ``max_steps_for_multiplication``, ``max_steps_for_turn``).
    """

    def __init__(self, epsilon: float = 0.02, s_max: float = 0.1, belt_trick: str = "automatic") -> None:
        self.epsilon, self.s_max = epsilon, s_max
        if belt_trick not in BELT_TRICK_MODES:
            raise ValueError(f"unknown belt trick mode {belt_trick!r}: expected one of {', '.join(BELT_TRICK_MODES)}")
        self.belt_trick_mode = belt_trick
        self.reset()

    @property
    def epsilon(self) -> float:
        return self._epsilon

    @epsilon.setter
    def epsilon(self, value: float) -> None:
        self._epsilon = _number("epsilon", value, MIN_EPSILON, MAX_EPSILON)

    @property
    def s_max(self) -> float:
        return self._s_max

    @s_max.setter
    def s_max(self, value: float) -> None:
        self._s_max = _number("s_max", value, MIN_S_MAX)

    @classmethod
    def from_geodesic(cls, w: VectorLike, **settings: Any) -> Self:
        """A demonstrator in the state with geodesic w (q = e^w).

        A geodesic within 1e-6 of length pi is taken to end on -1 exactly: single-precision
        storage (Blender's properties) rounds pi up, and e^w would then miss -1 on the
        wrong side of the sphere.
        """
        demonstrator = cls(**settings)
        w = tuple(float(c) for c in quat.as_vector(w))
        length = _length(w)
        if abs(length - math.pi) <= _SNAP_DISTANCE:
            demonstrator._set(_MINUS_ONE, _scaled(w, math.pi / length))
        elif length > math.pi:
            raise ValueError(f"a belt state needs |w| <= pi, got |w| = {length!r} for w = {list(w)}")
        else:
            demonstrator._set(quat.exp_of_floats(w), w)
        return demonstrator

    @classmethod
    def from_state(cls, state: State, **settings: Any) -> Self:
        """A demonstrator in ``state`` exactly, its q and w taken as they are (``from_geodesic``
        computes q = e^w again, which differs from the q a multiplication reached by rounding).

        ValueError unless |w| <= pi and q = e^w to 1e-9 (q = -1 when |w| = pi, the direction of w
        then free): a state this demonstrator could be in.
        """
        q = tuple(float(c) for c in quat.as_quaternion(state.q))
        w = tuple(float(c) for c in quat.as_vector(state.w))
        if not all(math.isfinite(c) for c in q + w) or _length(w) > math.pi * (1.0 + 1e-12):
            raise ValueError(f"a belt state needs a finite w with |w| <= pi, got w = {list(w)}")
        if math.dist(q, quat.exp_of_floats(w)) > 1e-9:
            raise ValueError(f"q = {list(q)} is not e^w for w = {list(w)}")
        demonstrator = cls(**settings)
        demonstrator._set(q, w)
        return demonstrator

    @property
    def q(self) -> np.ndarray:
        return np.array(self._q)

    @property
    def w(self) -> np.ndarray:
        return np.array(self._w)

    @property
    def state(self) -> State:
        return State(self.q, self.w)

    @property
    def at_minus_one(self) -> bool:
        return self._q == _MINUS_ONE

    def _set(self, q, w):
        self._sliding = False
        self._q = tuple(float(c) for c in q)
        w = tuple(float(c) for c in w)
        if _length(w) > _PI_BELOW:  # pi*d rounds past pi by an ulp in some norms
            w = _scaled(w, _PI_BELOW / _length(w))
        self._w = w
        return self.state

    # --- stated bounds ----------------------------------------------------------------

    def check_steps(self, moves: Iterable[StepBounded]) -> None:
        """ValueError, before any work, when the moves' stated step bounds (``move.max_steps``,
        ``presentation.program``) add up past one animation's cap, MAX_STEPS."""
        check_total_steps(sum(move.max_steps(self) for move in moves), "the program")

    def belt_trick_steps(self) -> int:
        """The steps of ``belt_trick``: ceil(pi/s_max) (the geodesic turns by pi, s_max a step)."""
        return math.ceil(math.pi / self.s_max)

    def passage_steps(self) -> int:
        """The most steps that one passage of the tag by -1 adds to those that turn it.

        3 ceil(pi/s_max) + 3. Along q e^{tau u} the geodesic's direction is that of the
        vector part, an ellipse about the origin (antipodal after tau = pi): while the
        swing counts (|w| > pi/2) it turns by at most pi per passage. Automatic: each
        regulated step swings it by at least s_max/2 and each slide at -1 by s_max, at
        most 2 ceil(pi/s_max) in all. Explicit: steering starts only where one step could
        swing the geodesic by more than s_max, within asin(epsilon/sin s_max) of -1, so it
        and the way back each take at most (pi^2/4)/s_max steps, and the belt trick
        ceil(pi/s_max). Plus a snap onto -1, a shortened step and one for rounding.
        """
        return 3 * math.ceil(math.pi / self.s_max) + 3

    def max_steps_for_multiplication(self, g: QuaternionLike | str) -> int:
        """The most steps ``multiply_by(g)`` (or ``multiply``, g an axis name) can take.

        ceil(a/epsilon) + ``passage_steps()``, a = |log g| <= pi (pi/2 for an axis): the
        steps aim along the geodesic to q g, a remaining angle of a, and a geodesic that
        short passes -1 at most once.
        """
        angle = math.pi / 2 if isinstance(g, str) else float(np.linalg.norm(quat.log(g)))
        return math.ceil(angle / self.epsilon) + self.passage_steps()

    def max_steps_for_turn(self, turn: float) -> int:
        """The most steps ``turn(axis, angle)`` can take: ValueError for a turn that is no
        positive finite number.

        ceil(turn/(2 epsilon)) + 1 + (floor(turn/(4 pi)) + 1) ``passage_steps()``: each
        step turns the tag by 2 epsilon but the last and those near -1, which the tag passes
        once per 720 degrees of a turn.
        """
        turn = _number("turn", turn, TURN_TOLERANCE)
        passages = math.floor(turn / (4.0 * math.pi)) + 1
        return math.ceil(turn / (2.0 * self.epsilon)) + 1 + passages * self.passage_steps()

    def reset(self) -> State:
        """Back to the 1 state with an untwisted belt (section 5.1's space bar)."""
        return self._set(_ONE, (0.0, 0.0, 0.0))

    # --- one step --------------------------------------------------------------------

    def step(self, axis: str) -> State:
        """One tick of holding the key ``axis`` (i, j, k, -i, -j, -k): eq. 12 regulated by eq. 18."""
        return self._advance(_axis(axis), self.epsilon)

    def _direction(self):
        length = _length(self._w)
        return _scaled(self._w, 1.0 / length) if length > 0 else _K

    def _turned(self, u, angle):
        """(q0 e^{angle u}, its log continued from the current geodesic)."""
        q1 = _normalized(quat.hamilton_product(self._q, quat.exp_of_floats(_scaled(u, angle))))
        return q1, _log(q1, self._direction())

    def _advance(self, u, size):
        if self.at_minus_one:
            heading = _scaled(u, -1.0)  # -e^{a u} = e^{-(pi - a) u}: beyond -1 the geodesics point along -u
            angle = angle_between(self._direction(), heading)
            if angle > self.s_max or (self._sliding and angle > 0.0):  # a trick under way ends on pi*heading
                return self._slide_towards(heading)
        q1, w1 = self._turned(u, size)
        if equator_distance(self._w, w1) <= self.s_max:
            return self._set(q1, w1)
        if self.belt_trick_mode == "explicit":
            return self._steer_to_minus_one()
        return self._regulated(u, size)

    def _regulated(self, u, size):
        """A fraction of the step whose swing is within s_max, and at least _FULL_SWING s_max
        where the swing is continuous (bisection on lambda, at most _BISECTIONS halvings)."""
        w0 = self._w
        low, high, best, swing = 0.0, 1.0, None, 0.0
        for _ in range(_BISECTIONS):
            middle = 0.5 * (low + high)
            trial = self._turned(u, middle * size)
            trial_swing = equator_distance(w0, trial[1])
            if trial_swing <= self.s_max:
                low, best, swing = middle, trial, trial_swing
                if swing >= _FULL_SWING * self.s_max:
                    break
            else:
                high = middle
        if swing >= 0.5 * self.s_max:
            return self._set(*best)
        # The swing jumps: the path runs through -1, where the principal log flips.
        near = best[0] if best is not None else self._q
        if math.dist(near, _MINUS_ONE) <= _SNAP_DISTANCE:
            return self._set(_MINUS_ONE, _scaled(self._direction(), math.pi))
        return self._set(*(best if best is not None else self._turned(u, size)))

    def _steer_to_minus_one(self):
        """First remedy: turn the tag on along its own geodesic, towards -1 (swing 0)."""
        d = self._direction()
        length = _length(self._w) + self.epsilon
        if length >= math.pi:
            return self._set(_MINUS_ONE, _scaled(d, math.pi))
        w1 = _scaled(d, length)
        return self._set(quat.exp_of_floats(w1), w1)

    def _slide_towards(self, heading, via=None):
        """One step of the belt trick at -1: the geodesic pi*d turns towards pi*heading by s_max."""
        d = self._direction()
        if angle_between(d, heading) <= self.s_max:
            return self._set(_MINUS_ONE, _scaled(heading, math.pi))
        if via is None:
            along = _dot(heading, d)
            perpendicular = tuple(h - along * c for h, c in zip(heading, d))
            length = _length(perpendicular)
            via = _scaled(perpendicular, 1.0 / length) if length > 1e-9 else default_belt_trick_axis(d)
        d1 = tuple(math.cos(self.s_max) * c + math.sin(self.s_max) * v for c, v in zip(d, via))
        state = self._set(_MINUS_ONE, _scaled(d1, math.pi / _length(d1)))
        self._sliding = True
        return state

    def _log_to(self, target):
        """log(q^-1 target): the rest of the way to ``target``, as the exponent of a turn."""
        conjugate = (self._q[0], -self._q[1], -self._q[2], -self._q[3])
        return _log(quat.hamilton_product(conjugate, target), _K)

    # --- whole operations --------------------------------------------------------------

    def multiply(self, axis: str) -> list[State]:
        """Multiply q by the imaginary ``axis`` exactly, in regulated steps of at most epsilon.

        Returns the states after each step, one per animation frame (see ``multiply_by``).
        """
        return self.multiply_by((0.0,) + _axis(axis))

    def multiply_by(self, g: QuaternionLike) -> list[State]:
        """Multiply q on the right by the unit quaternion g exactly, in regulated steps.

        The steps aim at the exact product q g from wherever the tag is, so a belt trick on
        the way (which may divert the tag in explicit mode) still ends on q g; the last state
        is q g itself. For g = u, an imaginary, this is the multiplication of section 2.2;
        for a generator of a binary polyhedral group, a symmetry of a solid (section 5.2).

        A product within 1e-6 of -1 is -1 (as ``from_geodesic`` takes a geodesic within 1e-6 of
        length pi to end there), and the belt ends on the geodesic the steps arrived with: the
        last step, within epsilon of q g and swinging the geodesic by at most s_max, lands on
        q g exactly rather than a rounding beside it. At -1
        every geodesic of length pi is a belt (section 4.3); the principal log of a q that a
        rounding put beside -1 would pick the side of the sphere by the rounding's sign, a
        belt trick (swing pi, eq. 16-18) that nobody asked for: i j k from a state whose k is
        a rounding past k (single-precision keys: w = (pi/2 + 4e-8) k) would end on
        pi(-i - k)/sqrt(2) instead of pi k.
        """
        g = tuple(float(c) for c in quat.normalize(g))
        target = _normalized(quat.hamilton_product(self._q, g))
        if math.dist(target, _MINUS_ONE) <= _SNAP_DISTANCE:
            target = _MINUS_ONE
        bound = self.max_steps_for_multiplication(g)
        states: list[State] = []
        while True:
            remaining = self._log_to(target)
            angle = _length(remaining)
            if angle <= 1e-13:
                break
            if len(states) == bound:  # pragma: no cover - passage_steps() states why this cannot happen
                raise RuntimeError(f"multiplication by {g} took more than its stated {bound} steps")
            arrival = _log(target, self._direction())
            if angle <= self.epsilon and equator_distance(self._w, arrival) <= self.s_max:
                states.append(self._set(target, arrival))  # the last step: on q g itself
                break
            states.append(self._advance(_scaled(remaining, 1.0 / angle), min(self.epsilon, angle)))
        final = self._set(target, _log(target, self._direction()))
        if states:
            states[-1] = final
        else:
            states.append(final)
        return states

    def turn(self, axis: str, angle: float) -> list[State]:
        """Turn the tag about ``axis`` by ``angle`` radians, the key ``axis`` held down; the states.

        Section 5.1: holding k for 720 degrees (an angle of 4 pi) shows the automatic belt trick
        at the midway point and ends with the belt untwisted. Steps during a belt trick turn
        the tag little or not at all, so they add to the count; the last step is shortened
        to land on the angle (within TURN_TOLERANCE). ValueError, before any step, for an angle
        below TURN_TOLERANCE or one whose ``max_steps_for_turn`` exceeds MAX_STEPS.
        """
        u = _axis(axis)
        bound = self.max_steps_for_turn(angle)
        angle = float(angle)
        check_total_steps(bound, f"holding {axis} for a turn of {angle!r} radians")
        states: list[State]
        states, turned = [], 0.0
        for _ in range(bound):
            if turned >= angle - TURN_TOLERANCE:
                return states
            before = self._q
            states.append(self._advance(u, min(self.epsilon, 0.5 * (angle - turned))))
            relative = quat.hamilton_product((before[0], -before[1], -before[2], -before[3]), self._q)
            turned += 2.0 * math.atan2(_length(relative[1:]), abs(relative[0]))
        if turned >= angle - TURN_TOLERANCE:
            return states
        raise RuntimeError(
            f"holding {axis} took more than its stated {bound} steps "  # pragma: no cover
            f"to turn the tag by {angle} radians"
        )

    def belt_trick(self, via: VectorLike | None = None) -> list[State]:
        """The explicit belt trick at -1 (section 3, figure 3): w from pi*d to -pi*d, the tag still.

        ``via`` is the direction the geodesic passes through half way (default: see
        ``default_belt_trick_axis``). ValueError when the tag is not at -1.
        """
        if not self.at_minus_one:
            raise ValueError(
                f"a belt trick needs the -1 state (where the belt has a full twist), "
                f"the demonstrator is at q = {quat.format_quaternion(self._q)}"
            )
        d = self._direction()
        via = default_belt_trick_axis(d) if via is None else tuple(float(c) for c in quat.as_vector(via))
        along = _dot(via, d)
        via = tuple(v - along * c for v, c in zip(via, d))
        if _length(via) < 1e-9:
            raise ValueError(f"the belt trick's via direction must not be parallel to the geodesic {list(d)}")
        opposite = _scaled(d, -1.0)
        states = [self._slide_towards(opposite, via=_scaled(via, 1.0 / _length(via)))]
        for _ in range(self.belt_trick_steps()):
            if angle_between(self._direction(), opposite) <= 1e-12:
                return states
            states.append(self._slide_towards(opposite))
        raise RuntimeError(
            f"the belt trick took more than its stated {self.belt_trick_steps()} "  # pragma: no cover
            f"steps"
        )
