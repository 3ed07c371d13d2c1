"""Every public function and method of the core states the types of its parameters and of its
return (issue 18), as ``inspect.signature`` reads them, resolved as Python resolves them."""

import importlib
import inspect
import pkgutil
import types
from pathlib import Path

import qd_addon.core


def _package_modules(package):
    return [
        importlib.import_module(f"{package.__name__}.{info.name}") for info in pkgutil.iter_modules(package.__path__)
    ]


def _methods(cls):
    """(qualified name, function, is a method) of what ``cls`` defines itself: its public methods,
    properties' getters and setters, class and static methods, and its own ``__init__``."""
    for name, member in vars(cls).items():
        if name.startswith("_") and name != "__init__":
            continue
        if isinstance(member, property):
            functions = {name: member.fget, f"{name}.setter": member.fset}
        elif isinstance(member, (classmethod, staticmethod)):
            functions = {name: member.__func__}
        elif inspect.isfunction(member):
            functions = {name: member}
        else:
            continue
        for label, function in functions.items():
            if function is not None and function.__module__ == cls.__module__:  # not typing.Protocol's __init__
                yield f"{cls.__name__}.{label}", function, not isinstance(member, staticmethod)


def public_callables(module):
    """(qualified name, function, is a method) of what ``module`` itself defines publicly."""
    for name, value in vars(module).items():
        if name.startswith("_") or getattr(value, "__module__", None) != module.__name__:
            continue
        if inspect.isclass(value):
            yield from _methods(value)
        elif inspect.isfunction(inspect.unwrap(value)):
            yield name, inspect.unwrap(value), False


def missing_annotations(function, is_method):
    """The parameters (and 'return') of ``function`` without an annotation; the first parameter of
    a method (self or cls) is exempt. Annotations that do not resolve raise NameError."""
    signature = inspect.signature(function, eval_str=True)
    parameters = list(signature.parameters.values())[1 if is_method else 0 :]
    missing = [p.name for p in parameters if p.annotation is inspect.Parameter.empty]
    if signature.return_annotation is inspect.Signature.empty:
        missing.append("return")
    return missing


def unannotated(package):
    """{"module.name": its missing annotations} over every module of ``package``."""
    return {
        f"{module.__name__}.{name}": missing
        for module in _package_modules(package)
        for name, function, is_method in public_callables(module)
        if (missing := missing_annotations(function, is_method))
    }


def checked_callables(package):
    """What the check reaches in ``package``, {"module.name"}; AssertionError unless that is every
    module of the package, as its folder lists them."""
    found = {
        f"{module.__name__.rsplit('.', 1)[1]}.{name}"
        for module in _package_modules(package)
        for name, _, _ in public_callables(module)
    }
    on_disk = {path.stem for path in Path(package.__path__[0]).glob("*.py")}
    assert {name.split(".")[0] for name in found} == on_disk - {"__init__"}
    return found


def test_every_public_function_and_method_of_the_core_is_annotated():
    assert unannotated(qd_addon.core) == {}


def test_the_check_reaches_every_kind_of_callable_in_every_module():
    found = checked_callables(qd_addon.core)
    kinds = {
        "quat.exp",  # a function
        "quat.hamilton_product",  # an overloaded one
        "binary_groups.solid",  # a cached one
        "demonstrator.Demonstrator.__init__",
        "demonstrator.Demonstrator.from_geodesic",  # a class method
        "demonstrator.Demonstrator.epsilon",  # a property's getter
        "demonstrator.Demonstrator.epsilon.setter",
        "demonstrator.StepBounded.max_steps",  # a Protocol's
        "sphere_tracing.Camera.rays",  # a dataclass's
        "belt.Ribbon.samples",
    }
    assert kinds <= found
    assert "belt._OffsetSurface.vertices" not in found and "quat._unit" not in found


def test_the_check_names_what_is_not_annotated():
    module = types.ModuleType("example")
    exec(
        "class Shape:\n"
        "    def __init__(self, size: float) -> None: ...\n"
        "    def area(self, scale) -> float: ...\n"
        "    @property\n"
        "    def name(self): ...\n"
        "    @name.setter\n"
        "    def name(self, value) -> None: ...\n"
        "    @staticmethod\n"
        "    def unit(size) -> float: ...\n"
        "    def _private(self, x): ...\n"
        "def untyped(a: int, *rest, **options: str): ...\n"
        "def typed(a: int) -> int: ...\n",
        vars(module),
    )
    result = {name: missing_annotations(function, method) for name, function, method in public_callables(module)}
    assert result == {
        "Shape.__init__": [],
        "Shape.area": ["scale"],
        "Shape.name": ["return"],
        "Shape.name.setter": ["value"],
        "Shape.unit": ["size"],
        "untyped": ["rest", "return"],
        "typed": [],
    }
