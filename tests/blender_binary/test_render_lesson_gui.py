"""Render Lesson in a real session under Xvfb, with the extension installed from its zip:
render_lesson_gui_script.py (the session's --python startup script) opens its dialog as the
tab's button does, confirms it with Return, watches the render's progress while the interface
stays live, and stops a second render with Esc. The screenshots are kept (see the
``artifacts`` fixture)."""

import json

from tests.blender_binary.test_gui import SCREEN, display, gui_session, install_extension, keep

__all__ = ["display"]


def test_render_lesson_renders_shows_its_progress_and_stops_with_esc(chroot, display, tmp_path, artifacts):
    user = install_extension(chroot, tmp_path)
    shots, movie = tmp_path / "shots", tmp_path / "movies" / "lesson.mp4"
    shots.mkdir()
    session = gui_session(chroot, display, "render_lesson_gui_script.py", shots, movie, user=user, timeout=400)
    keep(shots, session, artifacts / "render_lesson")
    seen = json.loads((shots / "render_lesson.json").read_text())
    assert "timeouts" not in seen, seen
    assert seen["tab"] == "Quaternion" and seen["add"] == ["FINISHED"]
    assert seen["run1_invoke"] == seen["run2_invoke"] == ["RUNNING_MODAL"]  # the dialog, then the render
    # while it renders, the interface's timer reads its progress
    for run in ("run1", "run2"):
        phase, done, total = seen[f"{run}_progress"]
        assert phase == "rendering" and 3 <= done < total
        assert seen[f"{run}_status"] == f"Render Lesson: rendering frame {done} of {total}"
    # the first wrote the movie and its subtitles, and said so
    written = seen["run1_after"]
    assert written["files"] == ["captions", "lesson.mp4"] and written["movie"]
    assert sorted(p.name for p in (movie.parent / "captions").iterdir()) == ["lesson.srt", "lesson.vtt"]
    assert "Render Lesson: wrote the movie " + str(movie) in session.stdout
    frames, width, height = chroot.probe(movie)
    assert (width, height) == (320, 180) and frames > 24
    # the second, stopped with Esc mid-render, left nothing behind and the first's movie as it was
    assert any(name.startswith(".qd-tmp.") for name in seen["before_stop"]["files"])  # it was under way
    assert seen["run2_after"] == written
    # the open file: never replaced, its unsaved work and undo history kept (the add is the last step)
    assert seen["after"] == seen["before"] and "QD Belt" in seen["before"]["objects"]
    assert seen["undo"] == ["FINISHED"] and "QD Belt" not in seen["undone"]["objects"]
    shots_taken = sorted(p.name for p in shots.glob("*.png"))
    steps = [name[3:-4] for name in shots_taken if not name.endswith("-run2-stopping.png")]  # taken if still stopping
    assert steps == ["run1-dialog", "run1-rendering", "run1-ended", "run2-dialog", "run2-rendering", "run2-ended"]
    for name in shots_taken:  # the screen itself: Blender's window, not a black or blank image
        assert chroot.probe(shots / name)[1:] == SCREEN
        assert chroot.pixels(shots / name)[0].std() > 10, name
