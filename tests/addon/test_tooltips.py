"""The tooltips say what the program language is: every program a tooltip gives as an example
parses, and a tooltip that lists the tokens lists each of the language's keywords and axes and
nothing it refuses. The tooltips are read from the registered classes themselves (their
descriptions, else their docstrings, and their properties' descriptions); the language is
``presentation.program.parse``."""

import re

import pytest

import qd_addon
from qd_addon import properties
from qd_addon.presentation import program

EXAMPLE = re.compile(r"""such as (?:"([^"]+)"|'([^']+)')""")
TOKEN_LIST = re.compile(r"[Tt]okens(?:[^:;(]*:)? (.*?)(?:;| \(|\)|$)")
PLACEHOLDERS = {"AXIS": "k", "SECONDS": "1.5", "DEGREES": "90"}


def tooltips():
    """{where: text} of every class qd registers and of each of its properties."""
    found = {}
    for cls in (*qd_addon._classes(), *properties.CLASSES):
        text = getattr(cls, "bl_description", "") or cls.__doc__ or ""
        found[cls.__name__] = " ".join(text.split())
        for name, prop in getattr(cls, "__annotations__", {}).items():
            description = getattr(prop, "keywords", {}).get("description")
            if description:
                found[f"{cls.__name__}.{name}"] = description
    return found


def examples(text):
    """The programs written after "such as" in quotes."""
    return [double or single for double, single in EXAMPLE.findall(text)]


def listed_tokens(text):
    """The tokens a tooltip lists after "tokens" (and its words up to a colon), separated by
    commas and "or", up to a semicolon or a bracket."""
    listed = TOKEN_LIST.search(text)
    return [] if listed is None else [token for item in listed.group(1).split(", ") for token in item.split(" or ")]


def accepted(token):
    """Whether the language parses ``token`` alone, its placeholders (AXIS, SECONDS, DEGREES) filled."""
    try:
        program.parse(re.sub("|".join(PLACEHOLDERS), lambda name: PLACEHOLDERS[name.group()], token))
    except ValueError:
        return False
    return True


TOOLTIPS = tooltips()
LISTING = {where: text for where, text in TOOLTIPS.items() if listed_tokens(text)}


def test_the_tooltips_are_read_and_some_list_the_tokens():
    assert len(TOOLTIPS) > 50
    assert {"QD_OT_run_program", "QD_ObjectSettings.program"} <= LISTING.keys()


@pytest.mark.parametrize("where", sorted(where for where, text in TOOLTIPS.items() if examples(text)))
def test_every_example_program_parses(where):
    assert [example for example in examples(TOOLTIPS[where]) if not accepted(example)] == []


@pytest.mark.parametrize("where", sorted(LISTING))
def test_a_list_of_tokens_names_only_tokens_the_language_accepts(where):
    assert [token for token in listed_tokens(LISTING[where]) if not accepted(token)] == []


@pytest.mark.parametrize("where", sorted(LISTING))
def test_a_list_of_tokens_names_every_keyword_and_axis(where):
    named = {token.split(":")[0] for token in listed_tokens(LISTING[where])}
    assert [word for word in (*program.AXES, *program.KEYWORDS) if word not in named] == []


def test_a_stale_list_is_found():
    stale = 'Key a program, such as "i j step" (tokens i, j, k, -i, -j, -k, reset, wait:SECONDS; more)'
    assert examples(stale) == ["i j step"] and not accepted("i j step")
    assert [token for token in listed_tokens(stale) if not accepted(token)] == ["wait:SECONDS"]
    old = 'Key a whole program, such as "i j -k" (tokens i, j, k, -i, -j, -k, reset)'
    assert listed_tokens(old) == [*program.AXES, "reset"]
