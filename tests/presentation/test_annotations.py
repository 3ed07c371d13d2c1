"""Every public function and method of the presentation package states the types of its
parameters and of its return (issue 18), checked as the core's are (``tests/core/test_annotations``)."""

from pathlib import Path

import qd_addon.presentation
from tests.core.test_annotations import missing_annotations, package_modules, public_callables


def test_every_public_function_and_method_of_the_presentation_package_is_annotated():
    unannotated = {
        f"{module.__name__}.{name}": missing
        for module in package_modules(qd_addon.presentation)
        for name, function, is_method in public_callables(module)
        if (missing := missing_annotations(function, is_method))
    }
    assert unannotated == {}


def test_the_check_reaches_every_module_and_kind_of_callable_of_the_presentation_package():
    found = {
        f"{module.__name__.rsplit('.', 1)[1]}.{name}"
        for module in package_modules(qd_addon.presentation)
        for name, _, _ in public_callables(module)
    }
    modules = {name.split(".")[0] for name in found}
    folder = Path(__file__).resolve().parents[2] / "qd_addon" / "presentation"
    assert modules == {path.stem for path in folder.glob("*.py")} - {"__init__"}
    kinds = {
        "program.parse",  # a function
        "program.Multiply.states",  # a dataclass's method
        "program.Pause.max_steps",
        "pacing.Pace.frames",
        "pacing.Timeline.frames",  # a property's getter
        "typeset.Glyph.advance",
        "captions.ffmetadata",
        "eyepoint.direction",
    }
    assert kinds <= found
    assert "captions._Words.held" not in found and "pacing._Builder.move" not in found
