"""Outputs never destroy what is not theirs, tried as a hostile user would: folders, links and
pipes where outputs go, names with pattern characters and newlines, paths at Blender's limit,
folder outputs that are links or mount points, planted links at locks and temporaries, the
output folder removed mid-render, and a full disk; on both encoders (imageio-ffmpeg's ffmpeg,
and Blender's sequencer, which a Blender without the pipeline's packages uses)."""

import os
import re
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import bpy
import pytest

from qd_addon import safe_write, system
from qd_addon.pipeline import output
from qd_addon.pipeline import render as render_movie
from qd_addon.presentation import captions
from tests.pipeline.conftest import (
    STOPS,
    TERMINATE,
    WINDOWS,
    fill,
    read_png,
    run_in_another_process,
    snapshot,
    stop,
    temporaries,
)
from tests.pipeline.test_output import one_line

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "render_movie.py"
TINY = ["--resolution", "64x36", "--samples", "1", "--program", "i"]
SEQUENCER = "import sys; sys.modules['imageio_ffmpeg'] = None; "  # what a Blender without the package runs


@pytest.fixture(params=["imageio-ffmpeg", "sequencer"])
def encoder(request, monkeypatch):
    """Each encoder in turn: the sequencer where imageio_ffmpeg cannot be imported."""
    if request.param == "sequencer":
        monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)
    return request.param


def run(*arguments):
    return render_movie.main([*TINY, *map(str, arguments)])


def tree(folder):
    """Everything under ``folder``, links not followed: {relative path: what it is}."""
    found = {}
    for root, folders, files in os.walk(folder):
        for name in folders + files:
            path = Path(root) / name
            mode = os.lstat(path).st_mode
            if stat.S_ISLNK(mode):
                found[str(path.relative_to(folder))] = ("link", os.readlink(path))
            elif stat.S_ISREG(mode):
                found[str(path.relative_to(folder))] = ("file", path.read_bytes())
            else:
                found[str(path.relative_to(folder))] = ("folder" if stat.S_ISDIR(mode) else "other", stat.S_IFMT(mode))
    return found


def _folder_with_a_file(path):
    path.mkdir()
    (path / "notes.txt").write_text("mine")


def _link_to_a_file(path):
    (path.parent / "elsewhere.txt").write_text("mine")
    path.symlink_to(path.parent / "elsewhere.txt")


OBSTACLES = {  # (--out, what is planted, where, the run's other options)
    "a folder named like the subtitles": ("m.mp4", _folder_with_a_file, "captions/m.vtt", []),
    "a link named like the other subtitles": ("m.mp4", _link_to_a_file, "captions/m.srt", []),
    "a file where the subtitles' folder goes": ("m.mp4", lambda path: path.write_text("mine"), "captions", []),
    "a folder named like the movie": ("m.mp4", _folder_with_a_file, "m.mp4", []),
    "a link named like the still": ("s.png", _link_to_a_file, "s.png", []),
    "a dangling link named like the .blend": ("s.png", lambda path: path.symlink_to("nowhere"), "s.blend", ["b"]),
    "a folder named like a frame, whole run": ("f", _folder_with_a_file, "f/frame_0001.png", []),
    "a link named like a frame of the chunk": ("f", _link_to_a_file, "f/frame_0002.png", ["--frames", "1:2"]),
    "a file where the folder of frames goes": ("f", lambda path: path.write_text("mine"), "f", []),
    "a folder named like the twin's captions": ("t.html", _folder_with_a_file, "captions/t.vtt", []),
    "a file where the twin's captions' folder goes": ("t.html", lambda path: path.write_text("mine"), "captions", []),
}
if hasattr(os, "mkfifo"):  # a pipe in a folder is POSIX's (Windows keeps its pipes apart, in \\.\pipe\)
    OBSTACLES["a pipe named like the still"] = ("s.png", lambda path: os.mkfifo(path), "s.png", [])


@pytest.mark.parametrize(
    "case", [pytest.param(case, marks=[pytest.mark.links] if "link" in case else []) for case in sorted(OBSTACLES)]
)
def test_anything_not_the_runs_in_an_outputs_way_is_refused_before_any_work(tmp_path, capsys, case):
    out, plant, where, options = OBSTACLES[case]
    if "f/" in where:
        (tmp_path / "f").mkdir()
        (tmp_path / "f" / "frame_0003.png").write_bytes(b"a frame of an earlier chunk")
    (tmp_path / where).parent.mkdir(exist_ok=True)
    plant(tmp_path / where)
    options = ["--save-blend", tmp_path / "s.blend"] if options == ["b"] else options
    before = tree(tmp_path)
    assert run(*options, "--out", tmp_path / out) == 2
    message = one_line(capsys)
    assert message.startswith("render_movie.py: error: ") and str(tmp_path / where.split("/")[0]) in message
    assert tree(tmp_path) == before


@pytest.mark.links
def test_a_chunk_leaves_other_chunks_frames_and_a_whole_run_refuses_what_is_not_a_frame(tmp_path, capsys):
    frames = tmp_path / "f"
    assert run("--frames", "1:2", "--out", frames) == 0
    (frames / "frame_0009.png").symlink_to(tmp_path / "target.png")  # not the chunk's frame: left alone
    assert run("--frames", "3:4", "--out", frames) == 0
    assert sorted(os.listdir(frames)) == [*(f"frame_{n:04d}.png" for n in (1, 2, 3, 4, 9)), "qd-join.json"]
    assert not (tmp_path / "target.png").exists()
    capsys.readouterr()
    assert run("--out", frames) == 2  # a whole run would replace the folder, the link with it
    assert "frame_0009.png" in one_line(capsys) and (frames / "frame_0009.png").is_symlink()


# ffmpeg's image2 pattern, Blender's templates and frames, and where the system's names hold them
# (not Windows'), a protocol and a newline
PATTERN_NAME = "a%d%%b {x}{{ #c##" + ("" if WINDOWS else " http:d\ne")


def test_a_folder_named_with_pattern_characters_works(tmp_path, encoder):
    folder = tmp_path / PATTERN_NAME
    folder.mkdir()
    movie, frames = folder / "m.mp4", folder / "f"
    assert run("--frames", "1:3", "--out", movie) == 0
    assert run("--frames", "1:2", "--out", frames) == 0
    clip = bpy.data.movieclips.load(str(movie))
    assert (clip.frame_duration, tuple(clip.size)) == (3, (64, 36))
    assert sorted(os.listdir(folder)) == ["captions", "f", "m.mp4"]
    assert sorted(os.listdir(folder / "captions")) == ["m.srt", "m.vtt"]
    assert sorted(os.listdir(frames)) == ["frame_0001.png", "frame_0002.png", "qd-join.json"]
    assert read_png(frames / "frame_0002.png").shape == (36, 64, 4)
    assert os.listdir(tmp_path) == [PATTERN_NAME]  # nothing written where a pattern would have led


def test_messages_stay_on_one_line_whatever_a_name_holds(tmp_path, capsys):
    assert run("--out", tmp_path / "n\new.png") == 2  # a name to make: refused (Windows holds no newline)
    assert "'n\\new.png' holds '\\n'" in one_line(capsys)
    if not WINDOWS:  # a folder that is there is the system's own: POSIX's may hold a newline
        (tmp_path / "n\new").mkdir()
        assert run("--out", tmp_path / "n\new" / "s.png") == 0
        assert capsys.readouterr().out.splitlines()[-1].startswith(f"wrote the still {tmp_path}/n\\new/s.png ")


def _nested(tmp_path, length):
    """A folder under ``tmp_path`` whose absolute path is ``length`` bytes."""
    folder, left = tmp_path, length - len(os.fsencode(tmp_path))
    while left > 0:
        part = min(200, left - 1) if left > 201 else left - 1
        part = max(part, 1)
        folder = folder / ("d" * part)
        left -= part + 1
    assert len(os.fsencode(folder)) == length
    return folder


def test_paths_past_the_limits_are_refused_before_any_work_and_those_within_them_work(tmp_path, capsys):
    """Blender's limit (BLENDER_PATH_MAX bytes), and the system's where it is lower: Windows' MAX_PATH."""
    out = Path("s.png")
    blenders = output.BLENDER_PATH_MAX - 2 - safe_write.temporary_name_length(out)
    systems_limit = system.path_limit(tmp_path)[0]
    systems = systems_limit - 1 - safe_write.temporary_name_length(out)
    longest = min(blenders, systems)
    within = _nested(tmp_path, longest)
    assert run("--out", within / out) == 0
    assert read_png(within / out).shape == (36, 64, 4)  # written where it was asked, not a truncation of it
    past = _nested(tmp_path / "p", longest + 1)
    capsys.readouterr()
    assert run("--out", past / out) == 2
    limit = f"past its {output.BLENDER_PATH_MAX}" if blenders <= systems else f"past the system's {systems_limit}"
    assert limit in one_line(capsys)
    assert not (tmp_path / "p").exists()
    assert run("--frames", "1:2", "--out", within / "f") == 2  # the frames' temporaries are longer still
    assert not (within / "f").exists()


@pytest.mark.links
def test_a_folder_output_that_is_a_link_fills_the_folder_it_points_to(tmp_path):
    target, link = tmp_path / "disk" / "frames", tmp_path / "f"
    target.mkdir(parents=True)
    link.symlink_to(target)
    assert run("--frames", "1:2", "--out", link) == 0
    assert run("--frames", "3:3", "--out", link) == 0
    assert link.is_symlink() and sorted(os.listdir(target)) == [
        *(f"frame_{n:04d}.png" for n in (1, 2, 3)),
        "qd-join.json",
    ]
    assert run("--frames", "1:1", "--out", link) == 0 and run("--out", link, "--program", "reset") == 0
    assert link.is_symlink() and all(name.startswith("frame_") or name == "qd-join.json" for name in os.listdir(target))
    assert temporaries(tmp_path) == temporaries(tmp_path / "disk") == temporaries(target) == []


def test_a_mount_point_takes_chunks_and_refuses_a_whole_run(small_disk, capsys):
    assert run("--frames", "1:2", "--out", small_disk) == 0  # its temporaries inside it: the same file system
    assert sorted(os.listdir(small_disk)) == ["frame_0001.png", "frame_0002.png", "qd-join.json"]
    before = snapshot(small_disk)
    capsys.readouterr()
    assert run("--out", small_disk) == 2
    assert "is a mount point" in one_line(capsys) and snapshot(small_disk) == before
    assert temporaries(small_disk.parent) == []


@pytest.mark.links
def test_a_link_planted_as_a_lock_is_refused_and_its_target_never_made(tmp_path, capsys):
    target = tmp_path / "victim"
    (tmp_path / ".qd-lock.x.png").symlink_to(target)
    assert run("--out", tmp_path / "x.png") == 2
    assert "is a symbolic link, not a lock of qd's" in one_line(capsys)
    assert not target.exists() and not (tmp_path / "x.png").exists()


def test_a_folder_planted_as_a_lock_is_refused(tmp_path, capsys):
    (tmp_path / ".qd-lock.y.png").mkdir()
    assert run("--out", tmp_path / "y.png") == 2
    assert "is a folder, not a lock of qd's" in one_line(capsys) and not (tmp_path / "y.png").exists()


@pytest.mark.links
def test_a_temporary_is_made_exclusively_never_through_a_planted_link(tmp_path, monkeypatch):
    monkeypatch.setattr(safe_write.secrets, "token_hex", lambda _: "00000000")
    final = tmp_path / "x.png"
    planted = tmp_path / f".qd-tmp.{safe_write.HOST}.{os.getpid()}.00000000.png"
    planted.symlink_to(tmp_path / "victim")
    with pytest.raises(safe_write.WriteFailed, match="File exists"), safe_write.writing(final):
        pass
    assert not (tmp_path / "victim").exists() and planted.is_symlink()


def test_the_in_use_message_names_the_output_that_is_in_use(tmp_path, capsys):
    blend = tmp_path / "s.blend"
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, pathlib; from qd_addon import safe_write\n"
            "with safe_write.claimed(pathlib.Path(sys.argv[1])):\n    print('held', flush=True); sys.stdin.read()",
            str(blend),
        ],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        cwd=SCRIPT.parents[1],
    )
    try:
        assert holder.stdout.readline() == "held\n"
        assert run("--out", tmp_path / "m.mp4", "--save-blend", blend) == 2
        assert (
            one_line(capsys) == f"render_movie.py: error: {blend} is in use by another run (it holds .qd-lock.s.blend)"
        )
    finally:
        holder.communicate("")
    assert sorted(os.listdir(tmp_path)) == []


def _render_in_another_process(out, encoder_name, *arguments):
    return run_in_another_process(
        SCRIPT,
        *TINY[:4],
        *arguments,
        "--out",
        out,
        prelude=SEQUENCER if encoder_name == "sequencer" else "",
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


@pytest.mark.posix
@pytest.mark.parametrize("encoder_name", ["imageio-ffmpeg", "sequencer"])
def test_the_output_folder_removed_mid_render_fails_in_one_line_and_leaves_nothing(tmp_path, encoder_name):
    folder = tmp_path / "renders"
    process = _render_in_another_process(folder / "m.mp4", encoder_name, "--program", "i j", "--verbose")
    for line in process.stdout:
        if "Saved:" in line:
            break
    shutil.rmtree(folder)
    _, error = process.communicate(timeout=120)
    assert process.returncode == 1, error
    last = error.strip().splitlines()[-1]
    assert last.startswith(f"render_movie.py: failed: cannot write {folder / 'm.mp4'}: ") and "removed" in last
    assert os.listdir(tmp_path) == []  # no folder made again, no temporaries in one


@pytest.mark.parametrize("encoder_name", ["imageio-ffmpeg", "sequencer"])
def test_a_stop_leaves_the_previous_movie_and_no_temporaries_on_either_encoder(tmp_path, encoder_name):
    out = tmp_path / "m.mp4"
    assert run("--frames", "1:2", "--out", out) == 0
    before = snapshot(out), snapshot(captions.subtitle_file(out, ".vtt"))
    process = _render_in_another_process(out, encoder_name, "--program", "i j", "--verbose")
    for line in process.stdout:
        if "Saved:" in line:
            break
    stop(process, TERMINATE)  # SIGTERM; on Windows Ctrl+C
    _, error = process.communicate(timeout=60)
    assert process.returncode == STOPS[TERMINATE], error
    assert (snapshot(out), snapshot(captions.subtitle_file(out, ".vtt"))) == before and temporaries(tmp_path) == []
    assert temporaries(tmp_path / "captions") == []


def test_a_full_disk_is_named_as_such_by_either_encoder(small_disk, capsys, encoder):
    out = small_disk / "m.mp4"
    assert run("--frames", "1:2", "--out", out) == 0
    before = snapshot(out)
    fill(small_disk, 12 * 4096)  # the frames fit, the movie does not
    capsys.readouterr()
    assert run("--frames", "1:130", "--out", out) == 1
    assert one_line(capsys).startswith(f"render_movie.py: failed: cannot write {out}: No space left on device")
    assert snapshot(out) == before and temporaries(small_disk) == []


def test_every_phase_shows_in_the_progress(tmp_path, capsys):
    assert run("--frames", "1:4", "--out", tmp_path / "m.mp4") == 0
    lines = capsys.readouterr().out.splitlines()
    phases = [line.split(" frame ")[0] if " frame " in line else line for line in lines[:-1]]
    firsts = sorted(set(phases), key=phases.index)
    assert firsts == ["preparing", "rendering", "encoding the movie", "verifying the movie"]
    assert lines[0].startswith("preparing frame 1 of 4 ")  # at once, before any frame is rendered


MARKUP = "<!--<script> a & b <i>c</i> -->"  # a comment, a script, a tag, a cue's arrow
TIMING = "00:00:01,000 --> 00:00:02,000"  # a line that reads as a cue's timing
MARKUP_AS_SHOWN = f"{MARKUP}\n{TIMING}"
METADATA = "x = 1; #2 \\ y"  # what ffmpeg's chapter metadata escapes


def ffmpeg(*arguments):
    import imageio_ffmpeg

    command = [imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", *map(str, arguments)]
    return subprocess.run(command, capture_output=True, text=True, check=True).stdout


def ffmpeg_cues(path):
    """The cue texts ffmpeg decodes from a subtitle file (rewritten as WebVTT, which ffmpeg writes unescaped)."""
    blocks = ffmpeg("-i", path, "-f", "webvtt", "-").split("\n\n")[1:]
    return [block.split("\n", 1)[1] for block in blocks if "-->" in block]


def ffmpeg_chapter_titles(movie):
    text = ffmpeg("-i", movie, "-f", "ffmetadata", "-")
    titles = [line[len("title=") :] for line in text.split("[CHAPTER]")[1:] for line in [line_with_title(line)]]
    return [re.sub(r"\\(.)", r"\1", title, flags=re.S) for title in titles]


def line_with_title(chapter):
    return next(line for line in re.split(r"(?<!\\)\n", chapter) if line.startswith("title="))


def test_captions_with_markup_decode_in_ffmpeg_as_written(tmp_path):
    movie = tmp_path / "m.mp4"
    program = f'"{MARKUP}" +"{TIMING}" i "{METADATA}" j'
    assert run("--program", program, "--fps", "5", "--out", movie) == 0  # few frames, the same cues
    vtt_cues = ffmpeg_cues(captions.subtitle_file(movie, ".vtt"))
    srt_cues = ffmpeg_cues(captions.subtitle_file(movie, ".srt"))
    written = captions.parse_subtitles(captions.subtitle_file(movie, ".vtt").read_text(encoding="utf-8"))
    assert MARKUP_AS_SHOWN in vtt_cues and len(vtt_cues) == len(srt_cues) == len(written)  # none split or swallowed
    visible = [[cue.replace("\u2060", "") for cue in cues] for cues in (vtt_cues, srt_cues)]
    assert visible[0] == visible[1]  # SubRip's escape, a word joiner, is invisible (ffmpeg adds its own after a \\)
    assert [MARKUP, METADATA] == [title for title in ffmpeg_chapter_titles(movie) if title in (MARKUP, METADATA)]
