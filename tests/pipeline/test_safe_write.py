"""The pieces under every output: PNG and .blend checks against files Blender writes and damaged
copies of them, temporaries' names and the removal of dead runs', locks, the PNG writer on a full disk."""

import re
import subprocess
import sys

import bpy
import numpy as np
import pytest

from qd_addon import safe_write
from qd_addon.pipeline import cli
from tests.pipeline.conftest import fill, snapshot, temporaries


@pytest.fixture
def blender_png(tmp_path):
    """A 12x5 RGBA PNG written by Blender's own image writer."""
    image = bpy.data.images.new("written", 12, 5, alpha=True)
    try:
        image.pixels[:] = np.random.default_rng(3).random(12 * 5 * 4)
        image.filepath_raw, image.file_format = str(tmp_path / "blender.png"), "PNG"
        image.save()
    finally:
        bpy.data.images.remove(image)
    return tmp_path / "blender.png"


def damaged(path, data):
    path.write_bytes(data)
    return path


def test_check_png_accepts_whole_pngs_and_refuses_damaged_ones(tmp_path, blender_png):
    safe_write.check_png(blender_png, (12, 5))
    cli.write_png(tmp_path / "ours.png", np.zeros((4, 6, 3)))
    safe_write.check_png(tmp_path / "ours.png", (6, 4))
    data = blender_png.read_bytes()
    iend = data.rindex(b"IEND") - 4
    idat = data.index(b"IDAT") + 4
    flipped = bytearray(data)
    flipped[idat + 3] ^= 0xFF
    cases = {
        "no IEND": (data[:iend], "ends before its IEND"),
        "cut in the image data": (data[: idat + 5], "ends inside its IDAT"),
        "a flipped byte": (bytes(flipped), "IDAT chunk at byte"),
        "zero bytes": (b"", "not a PNG"),
    }
    for name, (content, cause) in cases.items():
        with pytest.raises(safe_write.Damaged, match=cause):
            safe_write.check_png(damaged(tmp_path / f"{name}.png", content))
    with pytest.raises(safe_write.Damaged, match="is 12x5, expected 64x36"):
        safe_write.check_png(blender_png, (64, 36))


@pytest.mark.parametrize("compress", [True, False])
def test_check_blend_finds_a_missing_tail_that_blenders_reader_accepts(tmp_path, compress):
    bpy.ops.wm.read_homefile(use_empty=True)
    whole = tmp_path / "whole.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(whole), copy=True, compress=compress)
    safe_write.check_blend_structure(whole)
    cut = damaged(tmp_path / "cut.blend", whole.read_bytes()[:-10])
    with bpy.data.libraries.load(str(cut)) as (found, _):
        assert list(found.scenes) == ["Scene"]  # Blender's reader alone would take it
    with pytest.raises(safe_write.Damaged, match="truncated"):
        safe_write.check_blend_structure(cut)


def test_temporaries_and_locks_fit_the_name_limit_and_are_unique(tmp_path):
    final = tmp_path / ("a" * 248 + ".mp4")
    names = {safe_write.temporary(final).name for _ in range(50)}
    assert len(names) == 50 and all(len(name) <= 255 and name.endswith(".mp4") for name in names)
    assert len(safe_write.lock_path(final).name) <= 255
    safe_write.discard_all()


def test_only_dead_runs_temporaries_and_unheld_locks_are_removed(tmp_path):
    finished = subprocess.Popen([sys.executable, "-c", "pass"])
    finished.wait()  # its pid now names no process
    running = subprocess.Popen([sys.executable, "-c", "import sys; sys.stdin.read()"], stdin=subprocess.PIPE)
    dead_file = tmp_path / f".qd-tmp.{safe_write.HOST}.{finished.pid}.00000000.mp4"
    dead_folder = tmp_path / f".qd-tmp.{safe_write.HOST}.{finished.pid}.11111111"
    live = tmp_path / f".qd-tmp.{safe_write.HOST}.{running.pid}.22222222.png"
    elsewhere = tmp_path / f".qd-tmp.{'0' * 8 if safe_write.HOST != '0' * 8 else '1' * 8}.{finished.pid}.3333.png"
    for path in (dead_file, live, elsewhere):
        path.write_bytes(b"x")
    dead_folder.mkdir()
    (dead_folder / "frame_0001.png").write_bytes(b"x")
    (tmp_path / ".qd-lock.old.mp4").write_bytes(b"")
    (tmp_path / "mine.png").write_bytes(b"x")
    with safe_write.claimed(tmp_path / "held.mp4"):
        safe_write.remove_dead_temporaries(tmp_path)
        assert temporaries(tmp_path) == sorted([".qd-lock.held.mp4", live.name, elsewhere.name])
    running.communicate(b"")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([live.name, elsewhere.name, "mine.png"])


def test_a_claimed_output_is_refused_until_released(tmp_path):
    out = tmp_path / "new" / "x.png"
    with safe_write.claimed(out):
        with (
            pytest.raises(safe_write.OutputInUse, match=re.escape(f"{out} is in use by another run")),
            safe_write.claimed(out),
        ):
            pass
    assert not (tmp_path / "new").exists()  # the folder it made, left empty, is gone again
    with safe_write.claimed(out):
        pass


def test_the_png_writer_on_a_full_disk_keeps_the_previous_image(small_disk):
    out = small_disk / "plot.png"
    cli.write_png_atomically(out, np.zeros((8, 8, 3)))
    before = snapshot(out)
    fill(small_disk)
    with pytest.raises(safe_write.WriteFailed, match=re.escape(f"{out}: No space left on device")):
        cli.write_png_atomically(out, np.random.default_rng(1).random((300, 300, 3)))
    assert snapshot(out) == before and temporaries(small_disk) == []
