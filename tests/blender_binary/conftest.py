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
import platform
import subprocess
import tempfile
import tomllib
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
PATH = "/usr/local/bin:/usr/bin:/bin"
MANIFEST = tomllib.loads((REPO / "blender_manifest.toml").read_text())
HOST_PLATFORM = "linux_" + {"x86_64": "x64", "aarch64": "arm64"}[platform.machine()]  # as Blender names its zips
HOST_ZIP = f"{MANIFEST['id']}-{MANIFEST['version']}-{HOST_PLATFORM}.zip"
# Wrapped around the chroot: a mount namespace of its own (private: nothing it mounts reaches the
# host) where the chroot's ffmpeg and ffprobe cannot run (/dev/null bound over them), and a
# network namespace with no network. Arguments: the chroot's root, then the command in it.
WITHOUT_FFMPEG = (
    "unshare",
    "--mount",
    "--net",
    "sh",
    "-c",
    'for tool in ffmpeg ffprobe; do mount --bind /dev/null "$0/usr/bin/$tool" || exit 1; done; exec chroot "$0" "$@"',
)


class Chroot:
    """Commands inside the chroot at ``root``, with a clean environment, from the repository."""

    def __init__(self, root, user, dist):
        self.root, self.user, self.dist, self.zips = root, user, dist, None

    def command(self, *argv, env=None, cwd=REPO, alone=False):
        """The host's command line that runs ``argv`` in the chroot, from ``cwd``; ``alone``: with
        no ffmpeg to run, none on PATH and no network (WITHOUT_FFMPEG)."""
        variables = {"PATH": "/nonexistent" if alone else PATH, "HOME": "/root", "LANG": "C.UTF-8", **(env or {})}
        return [
            *(WITHOUT_FFMPEG if alone else ("chroot",)),
            self.root,
            "/usr/bin/env",
            "-i",
            "-C",
            str(cwd),
            *(f"{k}={v}" for k, v in variables.items()),
            *map(str, argv),
        ]

    def run(self, *argv, env=None, cwd=REPO, timeout=300, check=True, alone=False):
        """``argv`` in the chroot; its stdout and stderr (merged, as text) in ``.stdout``."""
        result = subprocess.run(
            self.command(*argv, env=env, cwd=cwd, alone=alone),
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            timeout=timeout,
        )
        if check and result.returncode != 0:
            raise AssertionError(f"{' '.join(map(str, argv))} exited {result.returncode}:\n{result.stdout[-4000:]}")
        return result

    def blender(self, *args, user=None, alone=False, **kwargs):
        """The binary, with a user folder of its own (``user``, default an empty one for the session);
        ``alone``: with no ffmpeg to run, none on PATH and no network (WITHOUT_FFMPEG)."""
        env = {"BLENDER_USER_RESOURCES": str(user or self.user), **kwargs.pop("env", {})}
        return self.run("/usr/bin/blender" if alone else "blender", *args, env=env, alone=alone, **kwargs)

    def build_and_install(self, folder):
        """The platform zips built by Blender's command line (once a session: they take hundreds
        of MB), and this machine's installed into a fresh user folder, ``folder``/user; (the zips,
        the user folder). The manifest's wheels are fetched on the host first (the chroot has no pip)."""
        from scripts.build_extension import fetch_wheels

        if self.zips is None:
            fetch_wheels()
            self.blender(
                "--command", "extension", "build", "--split-platforms", "--source-dir", REPO, "--output-dir", self.dist
            )
            self.zips = sorted(self.dist.iterdir())
        zips, user = self.zips, folder / "user"
        installed = self.blender(
            "--command", "extension", "install-file", "-r", "user_default", "-e", self.dist / HOST_ZIP, user=user
        )
        assert 'Installed "quaternion_demonstrator"' in installed.stdout, installed.stdout
        return zips, user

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
    return Chroot(root, tmp_path_factory.mktemp("user"), tmp_path_factory.mktemp("dist"))


@pytest.fixture(scope="session")
def artifacts():
    """Where screenshots are kept (QD_ARTIFACTS, else a temporary folder); printed at the end."""
    folder = Path(os.environ.get("QD_ARTIFACTS") or tempfile.mkdtemp(prefix="qd-artifacts."))
    folder.mkdir(parents=True, exist_ok=True)
    yield folder
    print(f"\nscreenshots kept in {folder}")
