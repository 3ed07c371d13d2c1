"""A program as an animation with rhythm: frames of belt states, eased, held and regulated.

The demonstrator (``demonstrator``) turns a move into small steps; this module gives them
time. Each move's steps are split into runs: a *turn* (the tag rotates) or a *trick* (the
tag stays at -1 while the geodesic w slides across the sphere |w| = pi from pi*d towards
-pi*d, section 4.3; or, where the tag's path misses -1 narrowly, steps shortened to bound
the geodesic's swing, eq. 16-18). Every run is eased in and out (smoothstep,
s(u) = 3u^2 - 2u^3, on the step index), and between consecutive steps w is interpolated in
length and direction, so a trick stays on |w| = pi.

The tag's speed is how far its fastest point moves in a frame (``tag_speeds``: the belt's
free end x(1), eq. 14, and the tag plate's corners, carried by R(e^w)). The reference is a
multiplication from 1 at this pace: by k (the tag turns in place, the slowest) and by i
(it swings round, the fastest).

* a turn runs at the pace of a multiplication: ``multiply_seconds`` per half turn of the
  tag (multiplying by i, j or k turns it 180 degrees), so holding k through 720 degrees
  takes four multiplications' time;
* ``reset`` lasts at least ``reset_seconds`` and turns the tag no faster than a
  multiplication would (a reset from -1, a whole turn, takes two multiplications' time);
* a trick lasts at least ``trick_seconds``, and no frame of it moves the tag more than
  ``trick_speed_ratio`` times the fastest frame of multiplying by k (so also of i);
* no frame of a turn moves the tag more than ``trick_speed_ratio`` times the fastest frame
  of multiplying by i (this slows only swings near -1);
* after each move the state reached is held for ``hold_seconds``; ``pause`` holds longer;
* ``reset`` shrinks w to 0 along its own direction, so the twist 2|w| decreases
  monotonically (no belt trick, never more than the twist it starts from);
* narrated (``Pace.narration``: a teacher's cues, one a move), each move starts on the frame
  of its cue and lasts at least as long: the state reached is held until the next cue.
"""

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from ..core import belt as core_belt
from ..core import quat
from ..core.demonstrator import Demonstrator, State, equator_distance
from ..core.quat import FloatOrArray, NumberLike, VectorLike
from . import tag
from .program import AnyMove, Move, Pause, Reset, shown

_MAX_RETIMINGS = 12
TAG_POINTS = tag.speed_points()  # the free end and the default plate's corners (``tag``)


def _check(name, value, maximum, zero=False):
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or not ((0 <= value if zero else 0 < value) and value <= maximum)
    ):
        raise ValueError(f"{name} must be a number in {'[' if zero else '('}0, {maximum:g}], got {value!r}")


@dataclass(frozen=True)
class Pace:
    """The rhythm of a movie: durations in seconds (those of turns per half turn of the tag),
    ``fps`` frames a second; ``tag_points``: where the tag's speed is measured, offsets in
    the tag's frame; ``max_frames``: the longest movie allowed."""

    fps: float = 30.0
    multiply_seconds: float = 1.5
    hold_seconds: float = 2.5
    trick_seconds: float = 5.0
    trick_speed_ratio: float = 3.0
    pause_seconds: float = 1.0
    lead_in_seconds: float = 0.6
    reset_seconds: float = 1.2
    tag_points: tuple = TAG_POINTS
    max_frames: int = 108_000  # an hour at 30 fps
    narration: tuple = ()  # ((start, end) milliseconds) a move: each move starts at its cue

    def __post_init__(self):
        _check("fps", self.fps, 240)
        for name in ("multiply_seconds", "trick_seconds", "pause_seconds", "reset_seconds"):
            _check(name, getattr(self, name), 600)
        for name in ("hold_seconds", "lead_in_seconds"):  # 0: none (an operator keying one move)
            _check(name, getattr(self, name), 600, zero=True)
        _check("trick_speed_ratio", self.trick_speed_ratio, 100)
        if isinstance(self.max_frames, bool) or not isinstance(self.max_frames, int) or self.max_frames < 1:
            raise ValueError(f"max_frames must be a positive integer, got {self.max_frames!r}")
        _check_narration(self.narration)

    def frames(self, seconds: float) -> int:
        """The whole number of frames that lasts at least ``seconds``."""
        return math.ceil(seconds * self.fps - 1e-9)

    def cue_frames(self) -> list[tuple[int, int]]:
        """The narration's cues as frames: (the frame nearest each cue's start, the first frame
        at or after its end)."""
        return [(round(start * self.fps / 1000), self.frames(end / 1000)) for start, end in self.narration]


def _check_narration(narration):
    """ValueError unless ``narration`` is ((start, end) milliseconds) in order, none overlapping."""
    previous_end = 0
    for number, cue in enumerate(narration, 1):
        if not (isinstance(cue, tuple) and len(cue) == 2 and all(isinstance(t, int) for t in cue)):
            raise ValueError(f"narration cue {number} must be (start, end) in whole milliseconds, got {cue!r}")
        start, end = cue
        if not previous_end <= start < end:
            raise ValueError(
                f"narration cue {number} ({start} to {end} ms) must end after it starts and start no "
                f"earlier than the cue before it ends ({previous_end} ms)"
            )
        previous_end = end


@dataclass(frozen=True)
class Segment:
    """One move on the schedule: frames [start, end); the state reached is shown from ``still`` on.

    ``tricks``: the frame ranges [a, b) of the belt tricks within the move. ``move`` is None
    for the lead-in (the start state, held).
    """

    move: Move | None
    start: int
    still: int
    end: int
    state: State
    tricks: tuple = ()


@dataclass(frozen=True)
class Schedule:
    """Per-frame belt states (w, q: arrays (frames, 3) and (frames, 4)) and the segments."""

    pace: Pace
    w: np.ndarray
    q: np.ndarray
    segments: tuple

    @property
    def frames(self) -> int:
        return len(self.w)

    @property
    def seconds(self) -> float:
        return self.frames / self.pace.fps

    def distinct(self) -> np.ndarray:
        """Boolean per frame: True where the state differs from the frame before (frame 0: True)."""
        changed = np.ones(self.frames, dtype=bool)
        changed[1:] = np.any(self.w[1:] != self.w[:-1], axis=1)
        return changed

    def held_longer(self, holds: Iterable[tuple[int, int, bool]]) -> "Schedule":
        """The schedule with still frames added, the moves keeping their frames (and speed): for
        each (frame, count, later) of ``holds``, ``count`` copies of the state at ``frame - 1``
        inserted before ``frame`` (1 <= frame <= frames), as part of what starts there (``later``:
        the still before a move or a run of it, under its caption) or of what ends there (a hold
        made longer). ValueError past ``pace.max_frames``."""
        holds = sorted((frame, count, later) for frame, count, later in holds if count > 0)
        if any(not 1 <= frame <= self.frames for frame, _, _ in holds):
            raise ValueError(f"a hold is added before a frame from 1 to {self.frames}: {holds}")
        frames = self.frames + sum(count for _, count, _ in holds)
        if frames > self.pace.max_frames:
            raise ValueError(
                f"the movie would pass {self.pace.max_frames} frames ({self.pace.fps:g} fps) with its captions "
                f"held long enough to read: shorten the program, its captions or the durations"
            )
        repeats = np.ones(self.frames, dtype=int)
        for frame, count, _ in holds:
            repeats[frame - 1] += count

        def moved(boundary):
            return boundary + sum(
                count for frame, count, later in holds if boundary > frame or (boundary == frame and not later)
            )

        segments = tuple(
            replace(
                segment,
                start=moved(segment.start),
                still=moved(segment.still),
                end=moved(segment.end),
                tricks=tuple((moved(a), moved(b)) for a, b in segment.tricks),
            )
            for segment in self.segments
        )
        return Schedule(self.pace, np.repeat(self.w, repeats, axis=0), np.repeat(self.q, repeats, axis=0), segments)


def tag_points(
    w: VectorLike | Sequence[VectorLike], points: Sequence[VectorLike] | np.ndarray = TAG_POINTS, length: float = 1.0
) -> np.ndarray:
    """Where the tag's ``points`` (offsets in the tag's frame) are for each geodesic in ``w`` (n, 3):
    x(1) + R(e^w) p, with x(1) the belt's free end (eq. 14); shape (n, len(points), 3)."""
    w = np.reshape(np.asarray(w, dtype=float), (-1, 3))
    ends = core_belt.free_ends(w, length)
    return ends[:, None, :] + quat.rotate(quat.exp(w)[:, None, :], np.asarray(points, dtype=float)[None])


def tag_speeds(
    w: VectorLike | Sequence[VectorLike], points: Sequence[VectorLike] | np.ndarray = TAG_POINTS, length: float = 1.0
) -> np.ndarray:
    """How far the tag moves from each frame to the next (its fastest point), in belt lengths (n - 1,)."""
    return np.max(np.linalg.norm(np.diff(tag_points(w, points, length), axis=0), axis=2), axis=1)


def smoothstep(u: NumberLike) -> FloatOrArray:
    """3u^2 - 2u^3: from 0 to 1 with zero speed at both ends, 1.5 times the mean speed at u = 1/2."""
    u = np.clip(u, 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u)


def _unit(v, fallback):
    """The rows of ``v`` made unit length; ``fallback``'s row where a row of ``v`` is about 0."""
    length = np.linalg.norm(v, axis=1)[:, None]
    return np.where(length > 1e-6, v / np.maximum(length, 1e-300), fallback)


def _across(u):
    """A unit vector at right angles to each unit row of ``u``: along u x k, or u x i where u is
    along k (k the belt's rest direction)."""
    return _unit(np.cross(u, [0.0, 0.0, 1.0]), _unit(np.cross(u, [1.0, 0.0, 0.0]), u))


def _between(a, b, fraction):
    """w a fraction of the way from a to b: length interpolated, the direction along the great
    circle through both at an even pace, so a trick stays on |w| = pi (a normalized chord would
    crawl at both ends of a long swing and rush through its middle). From a direction to its
    opposite (the demonstrator's one-step trick at -1), the circle through u x k."""
    la, lb = np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1)
    both = (la > 1e-9) & (lb > 1e-9)
    ua, ub = _unit(a, a), _unit(b, b)
    cosine = np.clip(np.sum(ua * ub, axis=1), -1.0, 1.0)
    towards = _unit(ub - cosine[:, None] * ua, _across(ua))
    angle = np.arccos(cosine) * fraction
    arc = (np.cos(angle)[:, None] * ua + np.sin(angle)[:, None] * towards) * ((1.0 - fraction) * la + fraction * lb)[
        :, None
    ]
    return np.where(both[:, None], arc, (1.0 - fraction)[:, None] * a + fraction[:, None] * b)


def _sample(points, frames, by_length=False):
    """The run through ``points`` (n + 1 geodesics) eased over ``frames`` frames (the last:
    points[-1]), a step a share of the frames; ``by_length``: each step's share its length's
    (a trick's last slide, shortened to end on -pi u, takes its share of the swing, not half)."""
    ease = smoothstep(np.arange(1, frames + 1) / frames)
    position = ease * (len(points) - 1)
    if by_length and len(points) > 2:
        a, b = points[:-1], points[1:]
        along = np.concatenate(
            [[0.0], np.cumsum(np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.sum(a * b, axis=1)))]
        )
        if along[-1] > 0:  # steps that turn w: each its angle's share
            position = np.interp(ease * along[-1], along, np.arange(len(points)))
    index = np.minimum(position.astype(int), len(points) - 2)
    return _between(points[index], points[index + 1], position - index)


def _step_turns(q):
    """The tag's rotation in each step along the quaternions q (n, 4), radians, shape (n - 1,)."""
    relative = quat.mul(quat.conj(q[:-1]), q[1:])
    return 2.0 * np.arctan2(np.linalg.norm(relative[:, 1:], axis=1), np.abs(relative[:, 0]))


def _turn_angle(q):
    """The tag's rotation along the quaternions q (n, 4), radians."""
    return float(np.sum(_step_turns(q)))


def _trick_steps(start, states, epsilon, s_max):
    """For each step from ``start`` through ``states``: is it a step of a belt trick? The tag
    stays while w slides (across |w| = pi at -1), or, near a miss of -1, the step was shortened
    to keep the geodesic's swing within s_max (eq. 16-18). Every step at once: a program's
    lead-in and moves take hundreds of steps."""
    q = np.array([start.q] + [state.q for state in states])
    w = np.array([start.w] + [state.w for state in states])
    same_q = np.all(q[1:] == q[:-1], axis=1)
    same_w = np.all(w[1:] == w[:-1], axis=1)
    short = _step_turns(q) < 2.0 * epsilon * (1.0 - 1e-6)
    return [
        not still_w if still_q else bool(turns_little) and equator_distance(w[k], w[k + 1]) >= 0.5 * s_max
        for k, (still_q, still_w, turns_little) in enumerate(zip(same_q, same_w, short))
    ]


def _runs(start, states, epsilon, s_max):
    """The steps from ``start`` through ``states`` as runs [(kind, states)], kind "turn" or "trick"."""
    runs = []
    for state, trick in zip(states, _trick_steps(start, states, epsilon, s_max) if states else ()):
        kind = "trick" if trick else "turn"
        if runs and runs[-1][0] == kind:
            runs[-1][1].append(state)
        else:
            runs.append((kind, [state]))
    return runs


def _shrinking(state, epsilon):
    """Reset's path: w shrunk to 0 along its own direction in steps of at most epsilon."""
    length = float(np.linalg.norm(state.w))
    steps = math.ceil(length / epsilon)
    w = state.w * (1.0 - np.arange(1, steps + 1) / steps)[:, None]
    return [State(q, w) for q, w in zip(quat.exp(w), w)]


class _Builder:
    def __init__(self, pace, demonstrator):
        self.pace, self.demonstrator = pace, demonstrator
        slower, faster = reference_speeds(pace, demonstrator.epsilon, demonstrator.s_max)
        self.caps = {"trick": pace.trick_speed_ratio * slower, "turn": pace.trick_speed_ratio * faster}
        self.w, self.q, self.segments = [demonstrator.w], [demonstrator.q], []

    def _append(self, w, q, move):
        self.w.extend(w)
        self.q.extend(q)
        if len(self.w) > self.pace.max_frames:
            where = "the lead-in" if move is None else f"move {move.position} {shown(move.token)}"
            raise ValueError(
                f"the movie would pass {self.pace.max_frames} frames at {where} "
                f"({self.pace.fps:g} fps): shorten the program or the durations"
            )

    def _run_frames(self, kind, previous, states, reset=False):
        points = np.array([previous.w] + [state.w for state in states])
        pace, cap = self.pace, self.caps[kind]
        if kind == "trick":
            path = float(np.sum(tag_speeds(points, pace.tag_points)))
            frames = max(pace.frames(pace.trick_seconds), math.ceil(1.5 * path / cap))
        else:
            turn = _turn_angle(np.array([previous.q] + [state.q for state in states]))
            frames = _turn_frames(pace, turn)
            if reset:
                frames = max(frames, pace.frames(pace.reset_seconds))
        for _ in range(_MAX_RETIMINGS):
            w = _sample(points, frames, by_length=kind == "trick")
            fastest = float(np.max(tag_speeds(np.vstack([previous.w, w]), pace.tag_points)))
            if fastest <= cap:
                break
            frames = math.ceil(frames * fastest / cap * 1.01)
        else:  # pragma: no cover - each retiming scales the speeds down past the cap
            raise RuntimeError(f"a {kind} could not be slowed under {cap} belt lengths per frame")
        still = all(np.array_equal(state.q, previous.q) for state in states)
        q = np.tile(previous.q, (len(w), 1)) if still else quat.exp(w)
        q[-1], w[-1] = states[-1].q, states[-1].w  # the run ends on the demonstrator's state exactly
        return w, q

    def hold_until(self, frame, move):
        """Hold the last state until ``frame`` (the last segment ends there); ValueError, naming
        ``move`` (the one due then), if the schedule already runs past it."""
        if len(self.w) > frame:
            last = self.segments[-1]
            raise ValueError(
                f"move {move.position} {shown(move.token)} is due at {frame / self.pace.fps:.2f} s by its "
                f"narration cue, but the move before it runs to {len(self.w) / self.pace.fps:.2f} s "
                f"(it starts at {last.start / self.pace.fps:.2f} s): give that cue more time"
            )
        if frame > self.pace.max_frames:  # checked before the held frames are made
            raise ValueError(
                f"move {move.position} {shown(move.token)} is due at {frame / self.pace.fps:.2f} s by its narration "
                f"cue, past the {self.pace.max_frames} frames a movie may last ({self.pace.fps:g} fps)"
            )
        still = frame - len(self.w)
        self._append([self.w[-1]] * still, [self.q[-1]] * still, move)
        self.segments[-1] = replace(self.segments[-1], end=len(self.w))

    def move(self, move, hold=None):
        """Append ``move``: its motion, then the state reached held ``hold`` frames (default: the
        pace's hold, or a pause's length)."""
        pace, start, previous = self.pace, len(self.w), self.demonstrator.state
        if isinstance(move, Pause):
            states, still = [], pace.frames(move.seconds or pace.pause_seconds)
        elif isinstance(move, Reset):
            states, still = _shrinking(previous, self.demonstrator.epsilon), pace.frames(pace.hold_seconds)
            self.demonstrator.reset()
        else:
            try:
                states = move.states(self.demonstrator)
            except ValueError as error:
                raise ValueError(f"move {move.position} {shown(move.token)}: {error}") from None
            still = pace.frames(pace.hold_seconds)
        still = still if hold is None else hold
        tricks = []
        for kind, run in _runs(previous, states, self.demonstrator.epsilon, self.demonstrator.s_max):
            w, q = self._run_frames(kind, previous, run, reset=isinstance(move, Reset))
            if kind == "trick":
                tricks.append((len(self.w), len(self.w) + len(w)))
            self._append(w, q, move)
            previous = run[-1]
        arrival = len(self.w) - 1 if states else start
        self._append([self.w[-1]] * still, [self.q[-1]] * still, move)
        self.segments.append(Segment(move, start, arrival, len(self.w), self.demonstrator.state, tuple(tricks)))


@lru_cache(maxsize=64)
def reference_speeds(pace: Pace = Pace(), epsilon: float = 0.02, s_max: float = 0.1) -> tuple[float, float]:
    """How fast a multiplication moves the tag: the fastest frame (belt lengths a frame,
    ``tag_speeds``) of multiplying 1 by k (the tag turns in place) and by i (the tag swings
    round, the fastest), at this pace: (slower, faster)."""
    fastest, frames = [], _turn_frames(pace, math.pi)
    for axis in ("i", "k"):
        demonstrator = Demonstrator(epsilon=epsilon, s_max=s_max)
        start = demonstrator.state
        points = np.array([start.w] + [state.w for state in demonstrator.multiply(axis)])
        fastest.append(float(np.max(tag_speeds(np.vstack([start.w, _sample(points, frames)]), pace.tag_points))))
    return min(fastest), max(fastest)


def _turn_frames(pace, turn):
    """Frames for turning the tag by ``turn`` radians at ``multiply_seconds`` a half turn."""
    return max(1, pace.frames(pace.multiply_seconds * turn / math.pi))


def schedule(moves: Iterable[AnyMove], pace: Pace = Pace(), demonstrator: Demonstrator | None = None) -> Schedule:
    """The schedule of ``moves`` (a program parsed by ``program.parse``, or moves made by code)
    from the demonstrator's state (default: a new Demonstrator, at 1), which is left in the
    state reached.

    ValueError for bad input or a program whose steps could pass the demonstrator's cap
    (before any work), a belt trick away from -1 (naming the move), or a movie longer than
    ``pace.max_frames``.
    """
    if isinstance(moves, str):
        raise TypeError(f"pacing takes moves, not text: parse {shown(moves)} with program.parse first")
    moves = list(moves)
    if not isinstance(pace, Pace):
        raise ValueError(f"pace must be a Pace, got {pace!r}")
    demonstrator = Demonstrator() if demonstrator is None else demonstrator
    if pace.narration and len(pace.narration) != len(moves):
        raise ValueError(
            f"the narration has {len(pace.narration)} cues and the program {len(moves)} steps: give one cue per step"
        )
    demonstrator.check_steps(moves)
    builder = _Builder(pace, demonstrator)
    cues = pace.cue_frames()
    lead_in = max(0, cues[0][0] - 1) if cues else pace.frames(pace.lead_in_seconds)
    builder._append([builder.w[0]] * lead_in, [builder.q[0]] * lead_in, None)
    builder.segments.append(Segment(None, 0, 0, lead_in + 1, demonstrator.state))
    for n, move in enumerate(moves):
        if cues:
            builder.hold_until(max(cues[n][0], lead_in + 1), move)
            builder.move(move, hold=0)
        else:
            builder.move(move)
    if cues:
        builder.hold_until(max(cues[-1][1], len(builder.w)), moves[-1])
    return Schedule(pace, np.array(builder.w), np.array(builder.q), tuple(builder.segments))
