"""The demonstrator's program language: the moves of a lesson, parsed from one line of text.

A program is tokens separated by white space (ASCII's: space, tab, line feed, vertical tab,
form feed, carriage return; no other character separates tokens):

* ``i j k -i -j -k``: multiply the tag by that imaginary (section 2.2);
* ``reset``: back to the 1 state, the belt untwisted (section 5.1's space bar);
* ``trick``: the explicit belt trick at -1 (section 3, figure 3: k^2 = (-k)^2);
* ``hold:AXIS:DEGREES``: hold the key AXIS until the tag has turned DEGREES
  (``hold:k:720`` is section 5.1's automatic belt trick, back to 1 after 720 degrees);
* ``pause`` or ``pause:SECONDS``: keep still (the default pause, or SECONDS);
* ``"text"``: the caption of the next move, replacing the generated ones (shown while it
  moves and while the state it reaches is held);
  ``+"text"``: a caption added to the next move's generated ones;
  ``="text"`` right after a move: the caption of the state that move reaches, shown while it
  is held (``k ="i j k = -1" reset``).

Numbers (the seconds of a pause, the degrees of a hold) are ASCII decimals: digits 0 to 9, an
optional sign, point and exponent (``90``, ``2.5``, ``.5``, ``1e2``); a caption holds what the
captions' fonts can show (printable ASCII, the symbols and scripts of ``typeset``). Messages
quote a token with ``quoted``. The page's port (``assets/web/qd_core.js``) follows the same
grammar to the character and gives the same messages.

Moves carry no timing and no state: ``pacing`` turns them into frames, ``captions`` into
words. Each move can act on a demonstrator (``move.states(demonstrator)``), which is how
``Demonstrator.run`` and the pacing share one meaning of the language, and states the most
steps that can take (``move.max_steps(demonstrator)``), so that a whole program is bounded
(``Demonstrator.check_steps``) before any work.
"""

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import TypeAlias

from ..core.demonstrator import Demonstrator, State
from . import typeset

AXES = ("i", "j", "k", "-i", "-j", "-k")
KEYWORDS = ("reset", "trick", "pause", "hold")
MAX_TOKENS = 1000
MAX_CHARACTERS = 20_000
MAX_TURN_DEGREES = 7200.0
MAX_PAUSE_SECONDS = 600.0
MAX_CAPTION_CHARACTERS = 200
#: The language's white space: ASCII's, the same in every Python and every browser.
WHITE_SPACE = " \t\n\x0b\x0c\r"
#: An ASCII decimal number, as the language writes one.
NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
#: What a caption may hold: the characters the captions' fonts set (``typeset``).
CAPTION_CHARACTERS = frozenset(
    {character for character, style in typeset.ADVANCES if style == "regular"}
    | set(typeset.SUPERSCRIPT_DIGITS)
    | set(typeset.SUBSCRIPTS)
)
SYNTAX = (
    "expected i, j, k, -i, -j, -k, reset, trick, pause, pause:SECONDS, hold:AXIS:DEGREES, "
    '"caption", +"caption" or ="caption" (after a move)'
)


@dataclass(frozen=True)
class Move:
    """A move of a program: its token, its number in the program (1-based) and captions."""

    token: str
    position: int
    caption: str | None = None  # replaces the generated captions
    added: str | None = None  # shown with the generated captions
    reached: str | None = None  # the caption of the state reached, while it is held


@dataclass(frozen=True)
class Multiply(Move):
    axis: str = "i"

    def states(self, demonstrator: Demonstrator) -> list[State]:
        return demonstrator.multiply(self.axis)

    def max_steps(self, demonstrator: Demonstrator) -> int:
        return demonstrator.max_steps_for_multiplication(self.axis)


@dataclass(frozen=True)
class MultiplyBy(Move):
    """Multiply by any unit quaternion ``q``, such as a generator of a binary group (section 5.2),
    named ``name``; made by code, not parsed."""

    name: str = ""
    q: tuple = (1.0, 0.0, 0.0, 0.0)

    def states(self, demonstrator: Demonstrator) -> list[State]:
        return demonstrator.multiply_by(self.q)

    def max_steps(self, demonstrator: Demonstrator) -> int:
        return demonstrator.max_steps_for_multiplication(self.q)


@dataclass(frozen=True)
class Reset(Move):
    def states(self, demonstrator: Demonstrator) -> list[State]:
        return [demonstrator.reset()]

    def max_steps(
        self, demonstrator: Demonstrator
    ) -> int:  # animated, w shrinks by at most epsilon a step from |w| <= pi
        return math.ceil(math.pi / demonstrator.epsilon)


@dataclass(frozen=True)
class BeltTrick(Move):
    def states(self, demonstrator: Demonstrator) -> list[State]:
        return demonstrator.belt_trick()

    def max_steps(self, demonstrator: Demonstrator) -> int:
        return demonstrator.belt_trick_steps()


@dataclass(frozen=True)
class Turn(Move):
    axis: str = "k"
    degrees: float = 720.0

    def states(self, demonstrator: Demonstrator) -> list[State]:
        return demonstrator.turn(self.axis, math.radians(self.degrees))

    def max_steps(self, demonstrator: Demonstrator) -> int:
        return demonstrator.max_steps_for_turn(math.radians(self.degrees))


@dataclass(frozen=True)
class Pause(Move):
    seconds: float | None = None  # None: the pacing's default pause

    def states(self, demonstrator: Demonstrator) -> list[State]:
        return []

    def max_steps(self, demonstrator: Demonstrator) -> int:
        return 0


#: Any move a program holds or code makes: what ``parse`` returns and ``pacing`` keys.
AnyMove: TypeAlias = Multiply | MultiplyBy | Reset | BeltTrick | Turn | Pause


SHOWN_CHARACTERS = 40  # of a token or a program echoed in a message
_ESCAPES = {"\\": "\\\\", "\t": "\\t", "\n": "\\n", "\r": "\\r"}


def quoted(text: str) -> str:
    """``text`` in quotes for a message, as Python's repr quotes it, except that every character
    a caption cannot hold is escaped (\\xNN, \\uNNNN, \\UNNNNNNNN) whatever Unicode's tables say
    of it: a no-break space, a fullwidth digit or a control shows as what it is."""
    quote = '"' if "'" in text and '"' not in text else "'"
    written = []
    for character in text:
        code = ord(character)
        if character == quote:
            written.append("\\" + character)
        elif character in _ESCAPES:
            written.append(_ESCAPES[character])
        elif character in CAPTION_CHARACTERS:
            written.append(character)
        else:
            written.append(
                f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}" if code < 0x10000 else f"\\U{code:08x}"
            )
    return quote + "".join(written) + quote


def shown(text: str, limit: int = SHOWN_CHARACTERS) -> str:
    """``text`` as a message quotes it (``quoted``), cut after ``limit`` characters ('...' and the
    length said), so that a long caption or program is never echoed whole."""
    if len(text) <= limit:
        return quoted(text)
    return f"{quoted(text[:limit])}... ({len(text)} characters)"


def _problem(position, token, message):
    return ValueError(f"program token {position} {shown(token)}: {message}")


def _number(position, token, text, name, maximum):
    if NUMBER.fullmatch(text) is None:
        raise _problem(position, token, f"{name} {shown(text)} is not a number")
    value = float(text)
    if not (math.isfinite(value) and 0 < value <= maximum):
        raise _problem(
            position,
            token,
            f"{name} must be in (0, {maximum:g}], got {text if len(text) <= SHOWN_CHARACTERS else shown(text)}",
        )
    return value


def _move(position, token, caption, added):
    keywords = {"token": token, "position": position, "caption": caption, "added": added}
    if token in AXES:
        return Multiply(axis=token, **keywords)
    if token == "reset":
        return Reset(**keywords)
    if token == "trick":
        return BeltTrick(**keywords)
    name, _, rest = token.partition(":")
    if name == "pause":
        if not _:
            return Pause(**keywords)
        return Pause(seconds=_number(position, token, rest, "the pause", MAX_PAUSE_SECONDS), **keywords)
    if name == "hold":
        axis, colon, degrees = rest.partition(":")
        if axis not in AXES or not colon:
            raise _problem(position, token, "a hold is hold:AXIS:DEGREES, AXIS one of i, j, k, -i, -j, -k")
        return Turn(axis=axis, degrees=_number(position, token, degrees, "the turn", MAX_TURN_DEGREES), **keywords)
    raise _problem(position, token, "unknown token")


def tokenize(text: str) -> list[tuple[int, str]]:
    """The tokens of a program with their positions: [(position, token)], quotes kept.

    ValueError for a program too long (checked first), an unclosed or empty caption.
    """
    if not isinstance(text, str):
        raise ValueError(f"a program is a string of tokens, got {text!r}")
    if len(text) > MAX_CHARACTERS:
        raise ValueError(f"a program has at most {MAX_CHARACTERS} characters, got {len(text)}")
    tokens: list[tuple[int, str]] = []
    index = 0
    while index < len(text):  # each pass consumes at least one character
        if text[index] in WHITE_SPACE:
            index += 1
            continue
        if len(tokens) == MAX_TOKENS:
            raise ValueError(
                f"a program has at most {MAX_TOKENS} tokens; token {MAX_TOKENS + 1} "
                f"starts at character {index + 1}: {quoted(text[index : index + 20])}"
            )
        quote = 1 if text.startswith('"', index) else 2 if text.startswith(('+"', '="'), index) else 0
        if quote:
            end = text.find('"', index + quote)
            if end < 0:
                raise _problem(len(tokens) + 1, text[index : index + 20], "the caption has no closing quote")
            end += 1
        else:
            end = index
            while end < len(text) and text[end] not in WHITE_SPACE and not text.startswith(('"', '+"', '="'), end):
                end += 1
        tokens.append((len(tokens) + 1, text[index:end]))
        index = end
    return tokens


def _is_control(character):
    code = ord(character)
    return code < 0x20 or 0x7F <= code < 0xA0


def _caption_text(position, token):
    body = token[token.index('"') + 1 : -1].strip(WHITE_SPACE)
    if not body:
        raise _problem(position, token, "the caption is empty")
    if len(body) > MAX_CAPTION_CHARACTERS:
        raise _problem(position, token, f"a caption has at most {MAX_CAPTION_CHARACTERS} characters")
    if any(_is_control(character) for character in body):
        raise _problem(position, token, "the caption has a control character")
    missing = next((character for character in body if character not in CAPTION_CHARACTERS), None)
    if missing is not None:
        raise _problem(
            position,
            token,
            f"the captions' fonts have no {quoted(missing)} (U+{ord(missing):04X}): a caption holds printable "
            f"ASCII, {typeset.MINUS} {typeset.TIMES} {typeset.DOT} {typeset.DEGREE}, superscript digits and subscripts",
        )
    return body


def _reached_problem(moves, caption, added):
    """Why a ``="text"`` cannot caption the state the last move reached, or None."""
    if caption is not None or added is not None:
        return "a state's caption follows its move, not another caption"
    if not moves:
        return "a state's caption follows the move that reaches the state"
    if moves[-1].reached is not None:
        return "two captions for one state"
    return None


def parse(text: str) -> list[AnyMove]:
    """The moves of a program (see the module's docstring).

    ValueError naming each bad token (its position and text, the first five) before any move is made.
    """
    moves: list[AnyMove] = []
    problems: list[str] = []
    caption: str | None = None
    added: str | None = None
    for position, token in tokenize(text):
        if token.startswith('="'):
            problem = _reached_problem(moves, caption, added)
            if problem:
                problems.append(str(_problem(position, token, problem)))
            else:
                moves[-1] = replace(moves[-1], reached=_caption_text(position, token))
            continue
        if token.startswith(('"', '+"')):
            text_of_caption = _caption_text(position, token)
            if token.startswith("+"):
                added = text_of_caption if added is None else f"{added}\n{text_of_caption}"
            elif caption is not None:
                raise _problem(position, token, "two captions for one move")
            else:
                caption = text_of_caption
            continue
        try:
            moves.append(_move(position, token, caption, added))
        except ValueError as error:
            problems.append(str(error))
        caption = added = None
    if problems:
        more = f" (and {len(problems) - 5} more)" if len(problems) > 5 else ""
        raise ValueError(f"{'; '.join(problems[:5])}{more}; {SYNTAX}")
    if caption is not None or added is not None:
        raise ValueError(f"the program ends with a caption ({shown(caption or added or '')}) and no move for it")
    return moves


def written_captions(moves: Sequence[Move]) -> list[str]:
    """The captions a program's author wrote for its moves (``"text"``, ``+"text"``, ``="text"``)."""
    return [text for move in moves for text in (move.caption, move.added, move.reached) if text is not None]


def parse_program(text: str) -> list[str]:
    """The tokens of the program's moves, e.g. ["i", "j", "-k", "reset"]; ValueError for bad input."""
    return [move.token for move in parse(text)]


def run_program(demonstrator: Demonstrator, text: str) -> list[State]:
    """Run a program such as "i j -k" or "k k reset" on a demonstrator: its states, one a step.
    ValueError, before any work, for a program whose steps could pass the demonstrator's
    MAX_STEPS (``Demonstrator.check_steps``)."""
    moves = parse(text)
    demonstrator.check_steps(moves)
    states = []
    for move in moves:
        states.extend(move.states(demonstrator))
    return states
