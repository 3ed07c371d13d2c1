"""Every public function and method of the presentation package states the types of its
parameters and of its return (issue 18), checked as the core's are (``tests/core/test_annotations``)."""

import qd_addon.presentation
from tests.core.test_annotations import checked_callables, unannotated


def test_every_public_function_and_method_of_the_presentation_package_is_annotated():
    assert unannotated(qd_addon.presentation) == {}


def test_the_check_reaches_every_module_and_kind_of_callable_of_the_presentation_package():
    found = checked_callables(qd_addon.presentation)
    kinds = {
        "program.parse",  # a function
        "program.Multiply.states",  # a dataclass's method
        "program.Pause.max_steps",
        "pacing.Pace.frames",
        "pacing.Schedule.frames",  # a property's getter
        "typeset.Glyph.advance",
        "captions.ffmetadata",
        "eyepoint.direction",
    }
    assert kinds <= found
    assert "captions._Words.held" not in found and "pacing._Builder.move" not in found
