"""The type checker's files (pyproject.toml's ``[tool.mypy]``: the core, the presentation and the
safe writes) give every public function type hints: each parameter and the return."""

import ast
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CHECKED = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["mypy"]["files"]
FILES = sorted(
    path for entry in CHECKED for path in ([ROOT / entry] if entry.endswith(".py") else (ROOT / entry).rglob("*.py"))
)


def unhinted(source):
    """(line, name) of the public functions and methods (of public classes) in ``source`` missing a
    parameter's hint or the return's (``__init__`` returns nothing to hint)."""
    missing = []

    def visit(body):
        for node in body:
            if isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
                visit(node.body)
            elif isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                if node.name.startswith("_") and node.name != "__init__":
                    continue
                arguments = node.args.posonlyargs + node.args.args + node.args.kwonlyargs
                arguments += [a for a in (node.args.vararg, node.args.kwarg) if a is not None]
                bare = [a for a in arguments if a.annotation is None and a.arg not in ("self", "cls")]
                if bare or (node.returns is None and node.name != "__init__"):
                    missing.append((node.lineno, node.name))

    visit(ast.parse(source).body)
    return missing


def test_unhinted_finds_what_lacks_a_hint():
    source = "def a(x: int) -> int: ...\ndef b(x) -> int: ...\ndef c(x: int): ...\ndef _d(x): ...\n"
    source += "class E:\n    def f(self, y: str) -> None: ...\n    def g(self, *rest): ...\n"
    assert unhinted(source) == [(2, "b"), (3, "c"), (7, "g")]


@pytest.mark.parametrize("path", FILES, ids=lambda path: str(path.relative_to(ROOT)))
def test_public_functions_have_type_hints(path):
    assert FILES and unhinted(path.read_text(encoding="utf-8")) == []
