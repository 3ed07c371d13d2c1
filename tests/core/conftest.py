"""The core's tests run in any Python with numpy and pytest; those that compare with
mathutils (which ships inside the bpy module) skip where bpy is missing."""

import pytest


@pytest.fixture(scope="session")
def mathutils():
    pytest.importorskip("bpy", reason="mathutils ships inside the bpy module, which is not installed here")
    return pytest.importorskip("mathutils")
