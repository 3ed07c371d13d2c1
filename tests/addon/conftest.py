"""Fixtures for the add-on tests: the add-on registered once, an empty scene per test."""

import bpy
import pytest

import qd_addon


@pytest.fixture(scope="session", autouse=True)
def addon():
    qd_addon.register()
    yield qd_addon
    qd_addon.unregister()


@pytest.fixture(autouse=True)
def empty_scene(addon):
    bpy.ops.wm.read_homefile(use_empty=True)
    yield bpy.context.scene


@pytest.fixture
def belt(empty_scene):
    assert bpy.ops.qd.add_demonstrator() == {"FINISHED"}
    return bpy.context.active_object
