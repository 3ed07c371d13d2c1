"""The layers' import rule, as CONTRIBUTING.md states it, held against every module's imports
(read with ast, function-level imports too): no import points up, the members of a bracketed
group do not import each other, the ground floor, the core and the presentation import what
CONTRIBUTING says and never bpy, and no module reaches itself through its imports."""

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "qd_addon"
BLENDER_MODULES = {"bpy", "bpy_extras", "bmesh", "mathutils", "gpu", "gpu_extras", "blf", "aud", "idprop", "imbuf"}
# What CONTRIBUTING's paragraph says each of these may import of qd's besides itself.
ONLY = {"bootstrap": set(), "system": set(), "safe_write": {"system"}, "core": set(), "presentation": {"core"}}
NO_BPY = set(ONLY)


def stated_order():
    """The layers from the bottom up, each a set (a bracketed group is one), from the sentence
    after "through a function-level import:" in CONTRIBUTING.md."""
    text = " ".join((ROOT / "CONTRIBUTING.md").read_text(encoding="utf-8").split())
    chain = re.search(r"through a function-level import: (.*?); the members", text)
    assert chain, "CONTRIBUTING.md no longer states the layers' order"
    return [set(re.findall(r"`([\w.]+)`", layer)) for layer in chain[1].split("←")]


ORDER = stated_order()
RANK = {name: rank for rank, layer in enumerate(ORDER) for name in layer}


def module_name(path):
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(path): path for path in sorted(PACKAGE.rglob("*.py"))}


def layer_of(module):
    """A module's layer: the package or module right under qd_addon, ``__init__`` for qd_addon's own."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def imports(module, source=None):
    """(line, what is imported: a qd_addon module, or the top-level name of another) of every
    import statement in ``module`` (its file's text, or ``source``), at any depth."""
    path = MODULES.get(module)
    is_package = path is not None and path.name == "__init__.py"
    package = module if is_package else module.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8") if source is None else source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            for alias in node.names:
                submodule = f"{target}.{alias.name}"
                found.append((node.lineno, submodule if submodule in MODULES else target))
    return found


def qd_imports(module):
    return [(line, target) for line, target in imports(module) if target.split(".")[0] == "qd_addon"]


def test_every_layer_is_stated_and_every_module_has_one():
    layers = {layer_of(module) for module in MODULES}
    assert layers == set(RANK), "CONTRIBUTING's order of the layers and qd_addon's packages differ"
    assert len(RANK) == sum(len(layer) for layer in ORDER), "a layer is named twice"


@pytest.mark.parametrize("module", sorted(MODULES))
def test_imports_point_down(module):
    source = layer_of(module)
    upward = [
        f"line {line}: {target}"
        for line, target in qd_imports(module)
        if layer_of(target) != source and RANK[layer_of(target)] >= RANK[source]
    ]
    assert not upward, f"{module} imports its own layer's group or a layer above it: {upward}"
    if source in ONLY:
        outside = {layer_of(target) for _, target in qd_imports(module)} - {source} - ONLY[source]
        assert not outside, f"{module} imports {outside}; CONTRIBUTING allows {ONLY[source] or 'nothing of qd'}"
    if source in NO_BPY:
        blender = [f"line {line}: {name}" for line, name in imports(module) if name.split(".")[0] in BLENDER_MODULES]
        assert not blender, f"{module} imports Blender's modules: {blender}"


def test_the_add_on_imports_bpy_only_in_register():
    tree = ast.parse((PACKAGE / "__init__.py").read_text(encoding="utf-8"))
    top_level = [node for node in tree.body if isinstance(node, ast.Import | ast.ImportFrom)]
    assert top_level == [], "qd_addon/__init__.py imports at module level"


def test_no_module_reaches_itself_through_its_imports():
    graph = {module: {target for _, target in qd_imports(module) if target in MODULES} for module in MODULES}
    circles = []
    for start in graph:
        stack, seen = [(start, (start,))], set()
        while stack:  # bounded: each module is expanded once a start
            module, path = stack.pop()
            for target in graph[module]:
                if target == start:
                    circles.append(" -> ".join((*path, start)))
                elif target not in seen:
                    seen.add(target)
                    stack.append((target, (*path, target)))
    assert circles == []


def test_the_reading_resolves_relative_imports_at_any_depth():
    """What the rule compares: a function-level relative import from the pipeline of the interface
    (up) and of the core (down), and a nested bpy import, as a module of the pipeline would hold them."""
    source = (
        "import numpy\n\ndef f():\n    from ..ui import panel\n    from ..core.quat import ONE\n    import bpy.props\n"
    )
    found = imports("qd_addon.pipeline.example", source)
    assert found == [(1, "numpy"), (4, "qd_addon.ui.panel"), (5, "qd_addon.core.quat"), (6, "bpy.props")]
    assert RANK[layer_of("qd_addon.ui.panel")] > RANK["pipeline"] > RANK[layer_of("qd_addon.core.quat")]


def sys_path_edits(source):
    """Lines of ``source`` that change ``sys.path`` (a call of one of its methods, or an assignment)."""
    edits = []
    for node in ast.walk(ast.parse(source)):
        target = node.func.value if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) else None
        targets = (
            node.targets if isinstance(node, ast.Assign) else [node.target] if isinstance(node, ast.AugAssign) else []
        )
        for path in [target, *targets]:
            if isinstance(path, ast.Attribute) and path.attr == "path" and getattr(path.value, "id", None) == "sys":
                edits.append(node.lineno)
    return sorted(edits)


def test_sys_path_edits_are_found():
    source = "import sys\nsys.path.insert(0, 'x')\nsys.path += ['y']\nsys.path = []\nprint(sys.path)\n"
    assert sys_path_edits(source) == [2, 3, 4]


@pytest.mark.parametrize("folder", ["qd_addon", "scripts", "tests", "benchmarks"])
def test_nothing_edits_sys_path(folder):
    """Entries find the package by running qd_addon/bootstrap.py (CONTRIBUTING, "How an entry
    finds the package"), the tests and the benchmarks from the repository."""
    edits = {
        str(path.relative_to(ROOT)): lines
        for path in sorted((ROOT / folder).rglob("*.py"))
        if (lines := sys_path_edits(path.read_text(encoding="utf-8")))
    }
    assert edits == {}
