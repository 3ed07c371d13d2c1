"""Shared fixtures. Tests run under the pip ``bpy`` module, which also provides mathutils."""

import numpy as np
import pytest

from qd_addon.pipeline.cli import end_bpy_module_process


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
    """Under the bpy module the test process leaves without the interpreter's teardown, with
    pytest's own status: the bpy 4.2 and 4.5 modules crash or hang in it (see
    ``end_bpy_module_process``)."""
    end_bpy_module_process(_exit_status)


NAMED_ONLY = ("web", "blender_binary", "players")


def pytest_ignore_collect(collection_path, config):
    """Three folders of tests run only when named on the command line (the folder or a file in
    it), never in the default run, and are never skipped: tests/web needs Chromium (run after
    scripts/setup_web_tests.sh), tests/blender_binary drives Debian's Blender in a chroot (root,
    2 GB, minutes: `bash scripts/debian_blender.sh test`), tests/players Debian's mpv and VLC.
    `.ci/run` runs them after the bpy suites; named without what they need, they fail."""
    if collection_path.name not in NAMED_ONLY or collection_path.parent != config.rootpath / "tests":
        return None
    named = [(config.invocation_params.dir / arg.split("::")[0]).resolve() for arg in config.args]
    return not any(path == collection_path or collection_path in path.parents for path in named) or None


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """A skip is a failure: nothing is skipped (CONTRIBUTING, "Standards for tests"); a test
    that needs what is missing fails, saying what."""
    outcome = yield
    report = outcome.get_result()
    if report.skipped and not hasattr(report, "wasxfail"):
        report.outcome = "failed"
        report.longrepr = f"skipped, which no test may be: {report.longrepr}"
