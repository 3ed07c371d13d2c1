"""The words that name code name what is there: each package's docstring names its modules and
only names that exist, CONTRIBUTING.md's Kind is the ``kinds.Kind`` protocol member for member,
and a count of the kinds is the count ``kinds.all_kinds()`` returns. Read from the source with
``ast``: plain Python, no bpy."""

import ast
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "qd_addon"
PACKAGES = sorted(init.parent for init in PACKAGE.rglob("__init__.py") if "__pycache__" not in init.parts)
CODE = re.compile(r"``([^`]+)``")
DOTTED = re.compile(r"[A-Za-z_]\w*(?:\.[A-Za-z_]\w*)*")
NUMBERS = {"one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "seven": 7, "eight": 8, "nine": 9}
COUNTED_KINDS = re.compile(rf"\b({'|'.join(NUMBERS)}|\d+) kinds\b", re.IGNORECASE)


def package_id(folder):
    return folder.relative_to(REPO).as_posix()


def modules(folder):
    """The modules of a package: its .py files but __init__ and its subpackages."""
    files = {path.stem for path in folder.glob("*.py") if path.name != "__init__.py"}
    return files | {path.parent.name for path in folder.glob("*/__init__.py")}


def tree(path):
    return ast.parse(path.read_text(encoding="utf-8"))


def top_level_names(module):
    """The names a module's body binds: its functions, classes, assignments and imports."""
    names = set()
    for node in module.body:
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            names.add(node.name)
        elif isinstance(node, ast.Assign | ast.AnnAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            names |= {name.id for target in targets for name in ast.walk(target) if isinstance(name, ast.Name)}
        elif isinstance(node, ast.Import | ast.ImportFrom):
            names |= {(alias.asname or alias.name).split(".")[0] for alias in node.names}
    return names


def resolves(dotted, folder):
    """Whether ``a.b.c`` names a module, a package or a top-level name, looked up from the
    package ``folder``, then from ``qd_addon`` and the repository (``qd_addon.core``)."""
    for base in (folder, PACKAGE, REPO):
        path, parts = base, dotted.split(".")
        while parts and ((path / parts[0]).is_dir() or (path / f"{parts[0]}.py").is_file()):
            path = path / parts.pop(0)
        if path == base:
            continue
        if not parts:
            return True
        module = path / "__init__.py" if path.is_dir() else path.with_suffix(".py")
        if len(parts) == 1 and parts[0] in top_level_names(tree(module)):
            return True
    return len(dotted.split(".")) == 1 and dotted in top_level_names(tree(folder / "__init__.py"))


def code_names(docstring):
    """The dotted names a docstring writes as code: ``register()`` is ``register``."""
    spans = [re.sub(r"\(.*\)$", "", span) for span in CODE.findall(docstring)]
    return [span for span in spans if DOTTED.fullmatch(span)]


def named_modules(docstring, folder):
    return {name.split(".")[0] for name in code_names(docstring)} & modules(folder)


def package_docstring(folder):
    return ast.get_docstring(tree(folder / "__init__.py")) or ""


@pytest.mark.parametrize("folder", PACKAGES, ids=package_id)
def test_each_package_docstring_names_every_module_of_it(folder):
    unnamed = modules(folder) - named_modules(package_docstring(folder), folder)
    assert sorted(unnamed) == []


@pytest.mark.parametrize("folder", PACKAGES, ids=package_id)
def test_each_package_docstring_names_only_what_exists(folder):
    assert [name for name in code_names(package_docstring(folder)) if not resolves(name, folder)] == []


def test_a_missing_or_made_up_module_is_found(tmp_path):
    (tmp_path / "__init__.py").write_text('"""``one`` and ``gone`` (``one.f``, ``one.nothing``)."""\n')
    (tmp_path / "one.py").write_text("def f(): ...\n")
    (tmp_path / "two.py").write_text("")
    docstring = package_docstring(tmp_path)
    assert modules(tmp_path) - named_modules(docstring, tmp_path) == {"two"}
    assert [name for name in code_names(docstring) if not resolves(name, tmp_path)] == ["gone", "one.nothing"]


def kind_protocol():
    """{member: its parameters as written, or None for an attribute} of ``kinds.Kind``."""
    (kind,) = [node for node in tree(PACKAGE / "kinds" / "__init__.py").body if getattr(node, "name", "") == "Kind"]
    members = {}
    for node in kind.body:
        if isinstance(node, ast.AnnAssign):
            members[node.target.id] = None
        elif isinstance(node, ast.FunctionDef):
            arguments = node.args
            arguments.args = arguments.args[1:]  # self: a module's function has none
            members[node.name] = ast.unparse(arguments)
    return members


def contributing_kind_members():
    """{member: parameters or None} of the bullets of CONTRIBUTING.md's "Adding a kind"."""
    text = (REPO / "CONTRIBUTING.md").read_text(encoding="utf-8")
    section = text.split("\n## Adding a kind", 1)[1].split("\n## ", 1)[0]
    bullets = re.finditer(r"^- `(\w+)(\(([^)]*)\))?`", section, re.MULTILINE)
    return {bullet.group(1): bullet.group(3) for bullet in bullets}


def test_contributing_gives_the_kind_protocol_member_for_member():
    assert contributing_kind_members() == kind_protocol()


def test_the_kind_protocol_is_read_whole():
    members = kind_protocol()
    assert {"ROLE", "refresh"} <= members.keys() and members["ROLE"] is None
    assert "obj" in members["refresh"]


def kinds_count():
    """How many kinds ``kinds.all_kinds()`` returns: the length of the tuple it returns."""
    (function,) = [
        node for node in tree(PACKAGE / "kinds" / "__init__.py").body if getattr(node, "name", "") == "all_kinds"
    ]
    (returned,) = [node.value for node in ast.walk(function) if isinstance(node, ast.Return)]
    return len(returned.elts)


def counted_kinds(text):
    """The numbers written before "kinds" ("three kinds", "4 kinds") in ``text``."""
    return [int(NUMBERS.get(word.lower(), word)) for word in COUNTED_KINDS.findall(text)]


def test_every_count_of_the_kinds_is_the_count_of_all_kinds():
    texts = [*PACKAGE.rglob("*.py"), REPO / "README.md", REPO / "CONTRIBUTING.md", *(REPO / "docs").glob("*.md")]
    counts = {path.relative_to(REPO).as_posix(): counted_kinds(path.read_text(encoding="utf-8")) for path in texts}
    assert {path: found for path, found in counts.items() if set(found) - {kinds_count()}} == {}
    assert counted_kinds("Three kinds of object, 4 kinds, kinds") == [3, 4]
