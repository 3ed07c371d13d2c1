"""A lesson rendered by a process of its own (pipeline.background, behind Render Lesson): its
command line, its progress read back, a stop asked through its standard input (Esc), and what
a process killed outright leaves, removed by its parent. Here the child is the bpy module's
Python, as Render Lesson starts it where there is no Blender binary."""

import sys

import pytest

from qd_addon.pipeline import background
from qd_addon.presentation.captions import subtitle_file

LONG = ["--program=i j k -i -j -k", "--resolution=64x36", "--fps=30"]  # 889 frames: long enough to stop mid-render


def test_the_child_is_blender_in_the_background_or_the_bpy_modules_python():
    argv = ["--program=i", "--out=x.mp4"]
    blender = background.child_command(argv, "Render Lesson", binary="/opt/blender/blender")
    assert blender[:5] == ["/opt/blender/blender", "-b", "--factory-startup", "--python-exit-code", "1"]
    assert blender[5] == "--python-expr" and blender[7:] == ["--", *argv]
    bootstrap = background.ROOT / "qd_addon" / "bootstrap.py"  # the package by its location, no sys.path edit
    assert repr(str(bootstrap)) in blender[6] and "sys.path" not in blender[6] and bootstrap.is_file()
    assert "child_main('Render Lesson', True)" in blender[6]
    module = background.child_command(argv, "Render Lesson", binary="", every_frame=False)
    assert module[:2] == [sys.executable, "-c"] and module[3:] == ["--", *argv]
    assert "child_main('Render Lesson', False)" in module[2]
    assert (background.ROOT / "qd_addon" / "pipeline" / "background.py").is_file()


def started(tmp_path, name="lesson.mp4"):
    """A child rendering the tour into tmp_path/out/name, read until its frames are rendering."""
    out = tmp_path / "out" / name
    job = background.Job(
        [*LONG, f"--out={out}"], "Render Lesson", [out, subtitle_file(out, ".vtt"), subtitle_file(out, ".srt")]
    )
    for _ in range(1200):  # at most about 10 minutes
        job.update(timeout=0.5)
        if job.finished or (job.progress and job.progress[0] == "rendering" and job.progress[1] >= 3):
            break
    assert not job.finished and job.progress[0] == "rendering", (job.progress, job.errors)
    return job, out


def test_a_finished_render_says_what_it_wrote(tmp_path):
    out = tmp_path / "new" / "deeper" / "i.png"
    job = background.Job(["--program=i", "--resolution=64x36", f"--out={out}"], "Render Lesson", [out])
    assert job.created == [tmp_path / "new" / "deeper", tmp_path / "new"]
    lines = []
    assert job.wait(echo=lambda stream, line: lines.append((stream, line))) == 0
    done, message = job.outcome()
    assert done and message.startswith(f"wrote the still {out} (frame ") and message == job.wrote
    assert ("stdout", message) in lines and out.is_file()


def test_a_stop_through_standard_input_leaves_nothing(tmp_path):
    job, out = started(tmp_path)
    assert job.wait(stop=True) == 130  # as SIGINT stops a run
    assert job.outcome() == (False, "cancelled: nothing was written, and every previous output is as it was")
    assert job.errors[-1] == "Render Lesson: stopped by SIGINT; previous outputs are unchanged"
    job.clean_up()
    assert not out.parent.exists()  # the folder made for the movie, left empty, is gone


def test_a_stopped_render_keeps_what_was_there(tmp_path):
    out = tmp_path / "out" / "lesson.mp4"
    out.parent.mkdir()
    previous = {
        name: f"the previous {name}".encode() for name in ("lesson.mp4", "captions/lesson.vtt", "captions/lesson.srt")
    }
    (out.parent / "captions").mkdir()
    for name, data in previous.items():
        (out.parent / name).write_bytes(data)
    job, _ = started(tmp_path)
    assert any(p.name.startswith(".qd-tmp.") for p in out.parent.iterdir())  # under way
    assert job.wait(stop=True) == 130
    job.clean_up()
    files = [p for p in out.parent.rglob("*") if p.is_file()]
    assert {p.relative_to(out.parent).as_posix(): p.read_bytes() for p in files} == previous


@pytest.mark.parametrize("how", ["terminate", "kill"])
def test_what_a_process_killed_outright_leaves_is_removed(tmp_path, how):
    """As Windows ends a process (TerminateProcess: no cleanup at all), here SIGKILL; SIGTERM
    for comparison, which the child handles itself."""
    job, out = started(tmp_path)
    assert any(p.name.startswith((".qd-tmp.", ".qd-lock.")) for p in out.parent.iterdir())
    getattr(job.process, how)()
    job.wait()
    job.clean_up()
    assert not out.parent.exists(), sorted(p.name for p in out.parent.iterdir())
    assert not job.outcome()[0]
