"""Fixtures for the render pipeline's tests."""

import bpy
import numpy as np
import pytest


@pytest.fixture(autouse=True)
def registered(addon):
    yield addon


def read_png(path):
    """An image's pixels (height, width, 4) through Blender's own reader."""
    image = bpy.data.images.load(str(path))
    try:
        width, height = image.size
        return np.array(image.pixels[:]).reshape(height, width, 4)
    finally:
        bpy.data.images.remove(image)
