"""Shared fixtures. Tests run under the pip ``bpy`` module, which also provides mathutils."""

from pathlib import Path

import numpy as np
import pytest

from scripts.qd_pipeline.cli import end_bpy_module_process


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


WEB_TESTS = Path(__file__).resolve().parent / "web"


def pytest_ignore_collect(collection_path, config):
    """The browser tests (tests/web) need Chromium: they run when named (pytest tests/web, as
    .ci/run does after scripts/setup_web_tests.sh), not in the default run."""
    if collection_path.resolve() != WEB_TESTS:
        return None
    named = [Path(arg.split("::")[0]).resolve() for arg in config.args]
    return not any(path == WEB_TESTS or WEB_TESTS in path.parents for path in named) or None


_exit_status = 0


def pytest_sessionfinish(session, exitstatus):
    global _exit_status
    _exit_status = int(exitstatus)


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    """Under the bpy module the test process leaves without the interpreter's teardown, with
    pytest's own status: the bpy 4.2 and 4.5 modules crash or hang in it (see
    ``end_bpy_module_process``)."""
    end_bpy_module_process(_exit_status)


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
