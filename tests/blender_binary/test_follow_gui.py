"""A follower in a real session (Xvfb): an edit of the followed object's keys is noticed after
the next frame change, and qd's timer samples the path again; so is one that leaves the current
frame's rotation as it was, after Blender's own update (follow_gui_script.py drives it)."""

import json

import pytest

from tests.blender_binary.conftest import REPO
from tests.blender_binary.test_gui import display, gui_session  # noqa: F401  (display: the fixture)


def test_an_edited_animation_is_followed_once_qds_timer_has_run(chroot, display, tmp_path):  # noqa: F811
    session = gui_session(
        chroot, display, "follow_gui_script.py", tmp_path, REPO, timeout=120, options=["--factory-startup"]
    )
    assert "Traceback" not in session.stdout, session.stdout
    result = json.loads((tmp_path / "follow.json").read_text())
    assert result["before_edit"] == pytest.approx([180.0, 360.0], abs=1e-3)
    assert result["stale_after_edit"] and not result["stale_later"]
    assert result["after_edit"] == pytest.approx([360.0, 0.0], abs=1e-3)  # two full turns: untwisted again
    # back to one turn at frame 49, whose rotation stays as it was: noticed all the same
    assert result["sampled_after_second_edit"] and not result["stale_at_the_end"]
    assert result["after_second_edit"] == pytest.approx([180.0, 360.0], abs=1e-3)
