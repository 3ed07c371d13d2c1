"""The program language: tokens to moves, captions, limits and errors."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from qd_addon.core import Demonstrator
from qd_addon.presentation import pacing, typeset
from qd_addon.presentation.program import (
    MAX_TOKENS,
    BeltTrick,
    Multiply,
    Pause,
    Reset,
    Turn,
    parse,
    parse_program,
    quoted,
    run_program,
    tokenize,
    written_captions,
)


def test_moves_of_every_token():
    moves = parse("i -j reset trick hold:k:720 hold:-i:90.5 pause pause:2.5")
    assert moves == [
        Multiply("i", 1, axis="i"),
        Multiply("-j", 2, axis="-j"),
        Reset("reset", 3),
        BeltTrick("trick", 4),
        Turn("hold:k:720", 5, axis="k", degrees=720.0),
        Turn("hold:-i:90.5", 6, axis="-i", degrees=90.5),
        Pause("pause", 7),
        Pause("pause:2.5", 8, seconds=2.5),
    ]


def test_existing_programs_parse_as_before():
    assert parse_program(" i  j -k reset ") == ["i", "j", "-k", "reset"]
    assert parse_program("k k reset") == ["k", "k", "reset"]
    assert parse_program("") == []


def test_captions_replace_or_add_to_the_next_move():
    moves = parse('"a flip" i +"first" +"second" j "now k" +"and more" k')
    assert [(move.caption, move.added) for move in moves] == [
        ("a flip", None),
        (None, "first\nsecond"),
        ("now k", "and more"),
    ]
    assert parse('  "  spaced out  "  i')[0].caption == "spaced out"
    assert parse('"i j = k"i')[0] == Multiply("i", 2, caption="i j = k", axis="i")
    assert [token for _, token in tokenize('i"x y"+"z" j')] == ["i", '"x y"', '+"z"', "j"]


def test_a_caption_after_a_move_is_the_state_it_reaches():
    moves = parse('"now k" k ="i j k = -1" +"more" reset pause ="still"')
    assert [(move.token, move.caption, move.reached, move.added) for move in moves] == [
        ("k", "now k", "i j k = -1", None),
        ("reset", None, None, "more"),
        ("pause", None, "still", None),
    ]
    assert [token for _, token in tokenize('k="x y"j')] == ["k", '="x y"', "j"]


@pytest.mark.parametrize(
    "program, message",
    [
        ("i x j 2", r"token 2 'x': unknown token; program token 4 '2': unknown token; expected i, j, k"),
        ("i hold:q:90", r"token 2 'hold:q:90': a hold is hold:AXIS:DEGREES"),
        ("hold:k", r"token 1 'hold:k': a hold is"),
        ("hold:k:abc", r"token 1 'hold:k:abc': the turn 'abc' is not a number"),
        ("hold:k:0", r"the turn must be in \(0, 7200\], got 0"),
        ("hold:k:nan", r"the turn 'nan' is not a number"),  # ASCII decimals only: no nan, inf, 1_0
        ("hold:k:1e9", r"got 1e9"),
        ("pause:-1", r"token 1 'pause:-1': the pause must be in \(0, 600\]"),
        ("pause:", r"token 1 'pause:': the pause '' is not a number"),
        ('i "unclosed j', r"token 2 '\"unclosed j': the caption has no closing quote"),
        ('"" i', r"token 1 '\"\"': the caption is empty"),
        ('"a" "b" i', r"token 2 '\"b\"': two captions for one move"),
        ('="a" i', r"token 1 '=\"a\"': a state's caption follows the move that reaches the state"),
        ('i ="a" ="b"', r"token 3 '=\"b\"': two captions for one state"),
        ('i "a" ="b" j', r"token 3 '=\"b\"': a state's caption follows its move, not another caption"),
        ('i "dangling"', r"ends with a caption \('dangling'\) and no move"),
        ('"tab\there" i', r"control character"),
        (["i"], r"a program is a string"),
    ],
)
def test_bad_programs_name_the_problem(program, message):
    with pytest.raises(ValueError, match=message):
        parse(program)


def test_more_than_five_bad_tokens_are_counted():
    with pytest.raises(ValueError, match=r"token 5 'e'.*\(and 2 more\)"):
        parse("a b c d e f g")


def test_length_is_checked_before_parsing():
    parse(" ".join(["i"] * MAX_TOKENS))
    with pytest.raises(ValueError, match=f"at most {MAX_TOKENS} tokens; token {MAX_TOKENS + 1} starts at character"):
        parse(" ".join(["i"] * MAX_TOKENS + ["nonsense"]))
    with pytest.raises(ValueError, match="at most 20000 characters"):
        parse("i " * 10_001)


def test_moves_act_on_a_demonstrator():
    """hold:k:720 is holding k through 4 pi (section 5.1: back to 1, untwisted); trick needs -1."""
    demonstrator = Demonstrator()
    states = run_program(demonstrator, "hold:k:720")
    np.testing.assert_allclose(states[-1].q, [1, 0, 0, 0], atol=1e-9)
    assert np.linalg.norm(states[-1].w) < 1e-6
    assert max(state.twist for state in states) == pytest.approx(2 * math.pi)
    assert run_program(demonstrator, "pause:3") == []
    states = run_program(Demonstrator(), "k k trick")
    np.testing.assert_allclose(states[-1].w, [0, 0, -math.pi], atol=1e-9)  # k^2 = (-k)^2: the twist reversed
    with pytest.raises(ValueError, match="needs the -1 state"):
        run_program(Demonstrator(), "i trick")


def test_a_program_whose_steps_could_pass_the_cap_is_refused_before_any_work():
    import time

    from qd_addon.core import Demonstrator
    from qd_addon.core.demonstrator import MAX_STEPS
    from qd_addon.presentation import pacing

    demonstrator = Demonstrator()
    per_move = demonstrator.max_steps_for_multiplication("i")
    fits = "i " * (MAX_STEPS // per_move)
    assert len(run_program(demonstrator, "k")) > 0
    started = time.perf_counter()
    with pytest.raises(ValueError, match="could take up to"):
        run_program(Demonstrator(), fits + "i")
    with pytest.raises(ValueError, match="could take up to"):
        pacing.schedule(parse(fits + "i"))
    assert time.perf_counter() - started < 0.5  # refused before any step
    with pytest.raises(ValueError, match="1000"):  # longer than the language allows at all
        pacing.schedule(parse("i " * 2000))


CORPUS = Path(__file__).with_name("program_corpus.json")


def corpus():
    """The shared corpus (tests/presentation/program_corpus.json, also read by the page's test
    tests/web/test_lesson.py): [(program, moves or None, message or None)], and its resolution."""
    document = json.loads(CORPUS.read_text(encoding="utf-8"))
    entries = [
        (entry["program"] * entry.get("repeat", 1) + entry.get("then", ""), entry.get("moves"), entry.get("error"))
        for entry in document["programs"]
    ]
    return entries, tuple(document["resolution"])


def what_the_command_line_makes_of(text, resolution):
    """What render_movie.py does with a program, step by step and in its order: it parses it,
    fits its captions to the frame, bounds its steps and plays it (pacing.schedule); the moves as
    [token, caption, added, reached], or ValueError."""
    moves = parse(text)
    for caption in written_captions(moves):
        typeset.fit_caption(caption, resolution)
    pacing.schedule(moves)
    return [[move.token, move.caption, move.added, move.reached] for move in moves]


def test_the_shared_corpus_is_accepted_and_refused_with_its_messages():
    """One grammar: ASCII white space, ASCII decimal numbers, captions of what the fonts set, ="..."
    after a move; every program of the corpus gives its moves or its message exactly."""
    entries, resolution = corpus()
    assert len(entries) >= 80 and sum(error is None for _, _, error in entries) >= 15
    for text, moves, message in entries:
        if message is None:
            assert what_the_command_line_makes_of(text, resolution) == moves, text
        else:
            with pytest.raises(ValueError) as raised:
                what_the_command_line_makes_of(text, resolution)
            assert str(raised.value) == message, text


@pytest.mark.parametrize(
    "text, expected",
    [
        ("i", "'i'"),
        ("it's", '"it\'s"'),
        ("'\"", "'\\'\"'"),
        ("a\\b", "'a\\\\b'"),
        ("\t\n\r\x00\x7f", "'\\t\\n\\r\\x00\\x7f'"),
        (
            "k\u00b2 = (\u2212k)\u00b2 \u00d7 \u00b7 \u00b0 B\u209c",
            "'k\u00b2 = (\u2212k)\u00b2 \u00d7 \u00b7 \u00b0 B\u209c'",
        ),
        ("\u00e9\u00a0\uff17\U0001f600\udc80", "'\\xe9\\xa0\\uff17\\U0001f600\\udc80'"),
    ],
)
def test_quoted_is_pythons_repr_with_every_character_a_caption_cannot_hold_escaped(text, expected):
    assert quoted(text) == expected
    if text.isascii() and text.isprintable():
        assert quoted(text) == repr(text)


def test_the_command_line_refuses_a_bad_program_with_the_languages_message(tmp_path, capsys):
    from qd_addon.pipeline import render

    for text, _, message in corpus()[0]:
        if message is not None and text in ("pause:1_0", "i\x1cj", 'i "unclosed'):
            assert render.main(["--program", text, "--out", str(tmp_path / "x.mp4")]) == 2
            said = capsys.readouterr().err.strip()  # the language's message, in the command line's sentence
            assert said.startswith("render_movie.py: error: --program ") and said.endswith(f"nor a program: {message}")
    assert list(tmp_path.iterdir()) == []
