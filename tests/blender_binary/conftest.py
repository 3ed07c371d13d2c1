"""Tests through a real Blender binary: Debian's ``blender`` package, in the chroot that
``scripts/debian_blender.sh`` sets up. Run them with (as root)

    bash scripts/debian_blender.sh test [pytest options]

which sets the chroot up once, mounts it with this repository and pytest's temporary folders
at their own paths, runs pytest on this folder with the host's .venv, and unmounts. A plain
``pytest`` leaves this folder out (``pytest_ignore_collect`` in tests/conftest.py: it needs root
and a 2 GB chroot, and takes minutes); named on the command line it is collected, and every
test fails, rather than skips, when the binary cannot be had.
"""

import json
import os
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
PATH = "/usr/local/bin:/usr/bin:/bin"


class Chroot:
    """Commands inside the chroot at ``root``, with a clean environment, from the repository."""

    def __init__(self, root, user):
        self.root, self.user = root, user

    def command(self, *argv, env=None, cwd=REPO):
        """The host's command line that runs ``argv`` in the chroot, from ``cwd``."""
        variables = {"PATH": PATH, "HOME": "/root", "LANG": "C.UTF-8", **(env or {})}
        return [
            "chroot",
            self.root,
            "/usr/bin/env",
            "-i",
            "-C",
            str(cwd),
            *(f"{k}={v}" for k, v in variables.items()),
            *map(str, argv),
        ]

    def run(self, *argv, env=None, cwd=REPO, timeout=300, check=True):
        """``argv`` in the chroot; its stdout and stderr (merged, as text) in ``.stdout``."""
        result = subprocess.run(
            self.command(*argv, env=env, cwd=cwd),
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            timeout=timeout,
        )
        if check and result.returncode != 0:
            raise AssertionError(f"{' '.join(map(str, argv))} exited {result.returncode}:\n{result.stdout[-4000:]}")
        return result

    def blender(self, *args, user=None, **kwargs):
        """The binary, with a user folder of its own (``user``, default an empty one for the session)."""
        env = {"BLENDER_USER_RESOURCES": str(user or self.user), **kwargs.pop("env", {})}
        return self.run("blender", *args, env=env, **kwargs)

    def probe(self, path):
        """(frame count, width, height) of a video or image, decoded by ffprobe."""
        out = self.run(
            "ffprobe",
            "-v",
            "error",
            "-count_frames",
            "-select_streams",
            "v:0",
            "-show_entries",
            "stream=nb_read_frames,width,height",
            "-of",
            "csv=p=0",
            path,
        ).stdout
        width, height, frames = (int(v) for v in out.strip().split(","))
        return frames, width, height

    def pixels(self, path):
        """The frames of a video or image as uint8 (frames, height, width, 3), decoded by ffmpeg."""
        _, width, height = self.probe(path)
        raw = subprocess.run(
            self.command("ffmpeg", "-v", "error", "-i", path, "-f", "rawvideo", "-pix_fmt", "rgb24", "-"),
            stdout=subprocess.PIPE,
            check=True,
            timeout=120,
        ).stdout
        return np.frombuffer(raw, np.uint8).reshape(-1, height, width, 3)


def result_of(output):
    """The JSON that a script run in Blender printed after 'RESULT ' (its last such line)."""
    lines = [line[7:] for line in output.splitlines() if line.startswith("RESULT ")]
    assert lines, output
    return json.loads(lines[-1])


@pytest.fixture(scope="session")
def chroot(tmp_path_factory):
    root = os.environ.get("QD_DEBIAN_ROOT")
    if not root:
        pytest.fail("QD_DEBIAN_ROOT is not set: run these tests with `bash scripts/debian_blender.sh test`")
    if not os.path.exists(os.path.join(root, "usr/bin/blender")):
        pytest.fail(f"no Blender in the chroot {root}: `bash scripts/debian_blender.sh setup` installs it")
    if not os.path.exists(root + str(REPO / "blender_manifest.toml")):
        pytest.fail(f"the repository is not mounted in {root}: run `bash scripts/debian_blender.sh test`")
    if not os.path.isdir(root + str(tmp_path_factory.getbasetemp())):
        pytest.fail(
            "pytest's temporary folder is not shared with the chroot: run `bash scripts/debian_blender.sh test`"
        )
    return Chroot(root, tmp_path_factory.mktemp("user"))


@pytest.fixture(scope="session")
def artifacts():
    """Where screenshots are kept (QD_ARTIFACTS, else a temporary folder); printed at the end."""
    folder = Path(os.environ.get("QD_ARTIFACTS") or tempfile.mkdtemp(prefix="qd-artifacts."))
    folder.mkdir(parents=True, exist_ok=True)
    yield folder
    print(f"\nscreenshots kept in {folder}")
