"""The states qd keyed, kept in double precision beside their single-precision keys.

Blender keeps a key (and a float property) in single precision, and the state read back from
the keys is not the state that was keyed: after i and j the keys hold w = (pi/2 + 4e-8) k, and
the next step of the demonstrator decides from that. Some of its decisions are discontinuous
in the state, so a rounding decides them. The regulation of eq. 16-18 (section 4.3) watches the
geodesic swing as the tag passes -1; multiplying (pi/2 + 4e-8) k by k aims at a q just past -1,
where the principal log (the geodesic from 1) flips to the other side of the sphere |w| = pi:
the swing is pi, and the regulated steps of eq. 18 animate a belt trick (217 frames instead
of 96) and end at w = pi(-i - k)/sqrt(2) instead of pi k. The same holds for a belt trick's
plane at -1 (chosen from w's direction) and the pacing's classification of steps (the tag
still at -1 or not, eq. 12's full step or a shortened one).

So nothing is decided from a rounded state: every state qd keys or writes where a move may
start (each state held, and the last) is also kept exactly, on the object
(``obj[PROPERTY]``, saved with the file and undone with it). ``recall`` finds the exact state
whose single-precision rounding is the state read back, so a move starts where the last one
ended, bit for bit, and pressing i, j, k one at a time keys what the program "i j k" keys.
Keys edited by hand (or saved before qd kept exact states) match no kept state; they are the
state as they are (``timeline.demonstrator_at``).
"""

import numpy as np

from ..core import State

PROPERTY = "qd_exact_states"
MOST = 1024  # states kept, the most recent: a lesson's holds, a long interactive session's ticks
_WIDTH = 7  # w (3) and q (4)


def _kept(obj):
    values = obj.get(PROPERTY)
    if values is None:
        return np.empty((0, _WIDTH))
    return np.asarray(values, dtype=float).reshape(-1, _WIDTH)


def starts(w):
    """The indices of the rows of ``w`` (n, 3) where a move may start: the first of each run of
    a state held (the same in the next row) and the last row."""
    w = np.asarray(w, dtype=float)
    same = np.all(w[1:] == w[:-1], axis=1)
    first = same & ~np.concatenate([[False], same[:-1]])
    return np.append(np.flatnonzero(first), len(w) - 1)


def remember(obj, w, q):
    """Keep the states (geodesics ``w`` (n, 3) and quaternions ``q`` (n, 4), in double precision)
    where a move may start (``starts``), the most recent MOST of all kept."""
    rows = np.hstack([np.asarray(w, dtype=float), np.asarray(q, dtype=float)])[starts(w)]
    latest = {}
    for row in np.vstack([_kept(obj), rows]):  # a state kept again moves to the end: the most recent
        latest.pop(row.tobytes(), None)
        latest[row.tobytes()] = row
    obj[PROPERTY] = np.concatenate(list(latest.values())[-MOST:]).tolist()


def recall(obj, w):
    """The exact State whose single-precision w is ``w`` (a state read from the keys or the
    property), the most recently kept if several are; None if no kept state rounds to it."""
    kept = _kept(obj)
    if not len(kept):
        return None
    rounded = np.asarray(w, dtype=np.float32)
    matches = np.flatnonzero(np.all(kept[:, :3].astype(np.float32) == rounded, axis=1))
    if not len(matches):
        return None
    row = kept[matches[-1]]
    return State(row[3:].copy(), row[:3].copy())
