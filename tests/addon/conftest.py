"""Fixtures for the add-on tests: an empty scene per test (the add-on is registered once)."""

import bpy
import pytest


@pytest.fixture(autouse=True)
def empty_scene(addon):
    bpy.ops.wm.read_homefile(use_empty=True)
    yield bpy.context.scene


@pytest.fixture
def belt(empty_scene):
    assert bpy.ops.qd.add_demonstrator() == {"FINISHED"}
    return bpy.context.active_object
