"""scripts/run.sh: each requirements file names its Python, and run.sh refuses what it cannot find."""

import os
import re
import subprocess
import sys
from pathlib import Path

import bpy
import pytest

REPO = Path(__file__).resolve().parents[2]


def test_the_requirements_file_of_the_running_bpy_names_the_running_python():
    running = ".".join(map(str, bpy.app.version))
    files = [
        path
        for path in REPO.glob("requirements*.txt")
        if re.search(rf"^bpy=={re.escape(running)}$", path.read_text(), re.MULTILINE)
    ]
    assert len(files) == 1, files
    first = files[0].read_text().splitlines()[0]
    assert first == f"# python: {sys.version_info.major}.{sys.version_info.minor}"


@pytest.mark.parametrize(
    "first_line, message",
    [
        ("# python: 2.1", "requirements-unhad.txt needs Python 2.1: install python2.1"),
        ("bpy==5.0.1", "requirements-unhad.txt does not start with a '# python: X.Y' line"),
    ],
)
def test_a_python_it_cannot_have_is_one_line_and_status_2(tmp_path, first_line, message):
    requirements = tmp_path / "requirements-unhad.txt"
    requirements.write_text(f"{first_line}\npytest\n")
    result = subprocess.run(
        ["bash", str(REPO / "scripts" / "run.sh"), "test"],
        capture_output=True,
        text=True,
        env={**os.environ, "QD_REQUIREMENTS": str(requirements)},
        timeout=60,
    )
    assert result.returncode == 2 and len(result.stderr.splitlines()) == 1 and message in result.stderr
    assert not (REPO / ".venv-unhad").exists()
