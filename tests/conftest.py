"""Shared fixtures. Tests run under the pip ``bpy`` module, which also provides mathutils."""

import numpy as np
import pytest


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


@pytest.fixture(scope="session")
def mathutils():
    import bpy  # noqa: F401  (mathutils ships inside the bpy module)
    import mathutils as module

    return module
