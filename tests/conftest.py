"""Shared fixtures. Tests run under the pip ``bpy`` module, which also provides mathutils."""

import numpy as np
import pytest


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


@pytest.fixture(scope="session")
def addon():
    """The add-on, registered once for the session (and unregistered at its end)."""
    import qd_addon

    qd_addon.register()
    yield qd_addon
    qd_addon.unregister()


@pytest.fixture(scope="session")
def mathutils():
    import bpy  # noqa: F401  (mathutils ships inside the bpy module)
    import mathutils as module

    return module


_exit_status = 0


def pytest_sessionfinish(session, exitstatus):
    global _exit_status
    _exit_status = int(exitstatus)


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    """The bpy 4.2 module segfaults at interpreter exit once a property with a Python update
    callback has been registered (reproduced with a one-property PropertyGroup, registered
    and unregistered again); Blender itself exits differently. Under bpy 4.2 the test
    process therefore leaves without the interpreter's teardown, with pytest's own status."""
    import sys

    bpy = sys.modules.get("bpy")
    if bpy is not None and bpy.app.version < (4, 3, 0):
        import os

        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(_exit_status)


BINARY_TESTS = "blender_binary"


def pytest_ignore_collect(collection_path, config):
    """Leave tests/blender_binary out unless it (or a file in it) is named on the command line.
    Those tests drive Debian's Blender in a chroot (root, 2 GB, minutes: see their conftest);
    `bash scripts/debian_blender.sh test` runs them, `.ci/run` after the bpy suites. Named,
    they run, and fail when the binary is missing; never skipped."""
    if collection_path.name != BINARY_TESTS or collection_path.parent != config.rootpath / "tests":
        return None
    named = (config.invocation_params.dir / arg.split("::")[0] for arg in config.args)
    return not any(collection_path == path or collection_path in path.resolve().parents for path in named) or None
