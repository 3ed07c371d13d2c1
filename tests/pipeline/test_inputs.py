"""What the command reads, tried as a hostile user would (qd_addon.pipeline.inputs): an input that
is one of the run's outputs, pipes, devices and files past their bounds given as a narration, a
recording or a join plan, cue times past any movie, names that are not UTF-8, recordings no
encoder keeps, messages echoing long texts, the default output's name, and run.sh from another
folder. Each refusal is exit 2 with one line, before anything is read or written."""

import contextlib
import os
import re
import subprocess
import sys
import threading
import time
import wave
from pathlib import Path

import pytest

from qd_addon.pipeline import render as render_movie
from qd_addon.pipeline import voice
from qd_addon.presentation import captions
from tests.pipeline.test_not_theirs import tree
from tests.pipeline.test_output import one_line

REPO = Path(__file__).resolve().parents[2]
TINY = ["--resolution", "64x36", "--samples", "1", "--fps", "4", "--program", "i"]
NARRATION = "WEBVTT\n\nNOTE the teacher's own\n\nstep 1\n00:00.000 --> 00:01.000 align:start\nthe tag &amp; its belt\n"


def run(*arguments):
    return render_movie.main([*TINY, *map(str, arguments)])


def refused(capsys, folder, arguments, *named):
    """The run exits 2 with one line holding each of ``named``, and nothing under ``folder`` changes."""
    before = tree(folder)
    capsys.readouterr()
    assert run(*arguments) == 2
    message = one_line(capsys)
    assert message.startswith("render_movie.py: error: ") and len(message) < 500, message
    for text in named:
        assert str(text) in message, message
    assert tree(folder) == before
    return message


# --- an input is an output ---------------------------------------------------------------------


def _narration(folder, name="lesson.vtt"):
    folder.mkdir(exist_ok=True)
    (folder / name).write_text(NARRATION, encoding="utf-8")
    return folder / name


def _previous_bundle(folder):
    assert run("--program", "reset", "--farm-bundle", folder / "b", "--out", "m.mp4") == 0
    (folder / "b" / "sound.wav").write_bytes(b"RIFF")  # as a bundle made with --audio holds it


CLASHES = {  # (set up: returns the options, the input named)
    "the narration is the movie's subtitles": lambda t: (
        ["--narration", _narration(t / "captions"), "--out", t / "lesson.mp4"],
        "--narration",
    ),
    "the narration is the movie's SubRip file": lambda t: (
        ["--narration", _narration(t / "captions", "lesson.srt"), "--out", t / "lesson.mp4"],
        "--narration",
    ),
    "the narration is the twin's captions": lambda t: (
        ["--narration", _narration(t / "captions"), "--out", t / "lesson.html"],
        "--narration",
    ),
    "the narration spelled another way": lambda t: (
        [
            "--narration",
            (_narration(t / "captions"), t / "sub")[1] / ".." / "captions" / "lesson.vtt",
            "--out",
            t / "lesson.mp4",
        ],
        "--narration",
    ),
    "the narration a link to the subtitles": lambda t: (
        ["--narration", _link(t / "mine.vtt", _narration(t / "captions")), "--out", t / "lesson.mp4"],
        "--narration",
    ),
    "the narration a hard link of the subtitles": lambda t: (
        ["--narration", _hard_link(t / "mine.vtt", _narration(t / "captions")), "--out", t / "lesson.mp4"],
        "--narration",
    ),
    "the narration is the baked scene": lambda t: (
        ["--narration", _narration(t, "s.blend"), "--save-blend", t / "s.blend", "--out", t / "m.png"],
        "--narration",
    ),
    "the narration inside the chunk's folder of frames": lambda t: (
        ["--narration", _narration(_folder(t / "f")), "--frames", "1:2", "--out", t / "f"],
        "--narration",
    ),
    "the narration is the voice's narration beside the subtitles": lambda t: (
        [
            "--narration",
            _narration(t / "captions", f"lesson{voice.NARRATION_SUFFIX}"),
            "--voice",
            "--out",
            t / "lesson.mp4",
        ],
        "--narration",
    ),
    "the narration is the voice's draft": lambda t: (
        ["--narration", _narration(t), "--voice-draft", t / "lesson.vtt"],
        "--narration",
    ),
    "the recording a link to the movie": lambda t: (
        ["--audio", _link(t / "voice.wav", _file(t / "lesson.mp4")), "--out", t / "lesson.mp4"],
        "--audio",
    ),
    "the recording inside the bundle it replaces": lambda t: (
        (_previous_bundle(t), ["--audio", t / "b" / "sound.wav", "--farm-bundle", t / "b", "--out", "m.mp4"])[1],
        "--audio",
    ),
    "the join plan a link to the subtitles": lambda t: (
        ["--join", _plan_linked(t, t / "captions" / "m.vtt"), "--out", t / "m.mp4"],
        "qd-join.json",
    ),
}


def _folder(path):
    path.mkdir(exist_ok=True)
    return path


def _file(path):
    path.write_bytes(b"a movie")
    return path


def _link(path, target):
    path.symlink_to(target)
    return path


def _hard_link(path, target):
    os.link(target, path)
    return path


def _plan_linked(folder, target):
    target.parent.mkdir(exist_ok=True)
    target.write_text("WEBVTT\n\n", encoding="utf-8")
    (folder / "f").mkdir()
    (folder / "f" / "qd-join.json").symlink_to(target)
    return folder / "f"


@pytest.mark.parametrize("case", sorted(CLASHES))
def test_an_input_that_is_an_output_is_refused_before_any_work(tmp_path, capsys, case):
    (tmp_path / "sub").mkdir()
    arguments, option = CLASHES[case](tmp_path)
    message = refused(capsys, tmp_path, arguments, option)
    assert "is also an output of this run" in message or "which this run writes" in message


def test_the_docs_narration_example_keeps_the_teachers_file(tmp_path, capsys, monkeypatch):
    """``--narration lesson.vtt --out lesson.mp4`` in one folder: the movie's subtitles go to
    captions/lesson.vtt, the teacher's file is kept as it was; that file as the input is refused."""
    monkeypatch.chdir(tmp_path)
    _narration(tmp_path)
    before = (tmp_path / "lesson.vtt").read_bytes()
    assert run("--narration", "lesson.vtt", "--out", "lesson.mp4") == 0
    assert (tmp_path / "lesson.vtt").read_bytes() == before  # its NOTE, cue id and settings kept
    (cue,) = captions.parse_subtitles((tmp_path / "captions" / "lesson.vtt").read_text(encoding="utf-8"))
    assert cue.text == "the tag & its belt"
    refused(
        capsys,
        tmp_path,
        ["--narration", "captions/lesson.vtt", "--out", "lesson.mp4"],
        "--narration captions/lesson.vtt",
    )


# --- unbounded narration, recordings and join plans -----------------------------------------


@contextlib.contextmanager
def unblocked(fifo, after=20.0):
    """A guard for a test of a FIFO: if a reader is still waiting on ``fifo`` after ``after``
    seconds, a writer opens and closes it (the reader then sees its end) and the test fails,
    instead of waiting for ever."""
    waited, done = [], threading.Event()

    def release():
        if done.wait(after):
            return
        while not done.is_set():
            try:
                os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
                waited.append(True)
            except OSError:
                time.sleep(0.1)

    thread = threading.Thread(target=release, daemon=True)
    thread.start()
    try:
        yield
    finally:
        done.set()
        thread.join()
    assert not waited, f"a reader waited on {fifo}"


def _sparse(path, size):
    with open(path, "wb") as stream:
        stream.truncate(size)
    return path


UNBOUNDED = {  # (the narration's path, made in the test's folder; what the message says)
    "a FIFO": (lambda t: (os.mkfifo(t / "n.vtt"), t / "n.vtt")[1], "it is a pipe, device or socket, not a file"),
    "/dev/zero": (lambda t: Path("/dev/zero"), "it is a pipe, device or socket"),
    "/dev/null": (lambda t: Path("/dev/null"), "it is a pipe, device or socket"),
    "a link to /dev/zero": (lambda t: _link(t / "n.vtt", "/dev/zero"), "it is a pipe, device or socket"),
    "a folder": (lambda t: _folder(t / "n.vtt"), "it is a folder, not a file"),
    "9 MB (sparse)": (lambda t: _sparse(t / "n.vtt", 9_000_000), "it has 9000000 bytes, more than the 8000000 allowed"),
    "a byte that is not UTF-8": (
        lambda t: (t / "n.vtt", (t / "n.vtt").write_bytes(b"WEBVTT\n\n\xff"))[0],
        "byte 9 is not UTF-8",
    ),
    "a cue 2000 hours in": (
        lambda t: _text(t / "n.vtt", "WEBVTT\n\n2000:00:00.000 --> 2000:00:01.000\nlate\n"),
        "line 3: a cue time of 2000 hours is past 24",
    ),
    "400-digit hours": (
        lambda t: _text(t / "n.vtt", f"WEBVTT\n\n{'9' * 400}:00:00.000 --> {'9' * 400}:00:01.000\nlate\n"),
        "line 3: a cue time of 999999999999... hours",
    ),
    "a cue after the longest movie at 4 fps": (
        lambda t: _text(t / "n.vtt", "WEBVTT\n\n00:00.000 --> 02:30:00.001\nthe whole lesson\n"),
        "cue 1 ends at 9000 s, past the 9000 s a movie may last (36000 frames at 4 fps)",
    ),
}


def _text(path, text):
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize("case", sorted(UNBOUNDED))
def test_a_narration_is_a_regular_file_bounded_before_it_is_read(tmp_path, capsys, case):
    make, said = UNBOUNDED[case]
    narration = make(tmp_path)
    with unblocked(narration) if case == "a FIFO" else contextlib.nullcontext():
        refused(
            capsys,
            tmp_path,
            ["--narration", narration, "--out", tmp_path / "m.mp4"],
            f"--narration {narration}: {said}",
        )


def test_a_recording_or_a_join_plan_that_is_a_pipe_or_a_device_is_refused_without_waiting(tmp_path, capsys):
    os.mkfifo(tmp_path / "voice.wav")
    with unblocked(tmp_path / "voice.wav"):
        refused(capsys, tmp_path, ["--audio", tmp_path / "voice.wav", "--out", tmp_path / "m.mp4"], "it is a pipe")
    refused(
        capsys, tmp_path, ["--audio", _link(tmp_path / "z.wav", "/dev/zero"), "--out", tmp_path / "m.mp4"], "a pipe"
    )
    frames = _folder(tmp_path / "frames")
    os.mkfifo(frames / "qd-join.json")
    with unblocked(frames / "qd-join.json"):
        refused(capsys, tmp_path, ["--join", frames, "--out", tmp_path / "m.mp4"], "qd-join.json: it is a pipe")
    (frames / "qd-join.json").unlink()
    _link(frames / "qd-join.json", "/dev/zero")
    refused(capsys, tmp_path, ["--join", frames, "--out", tmp_path / "m.mp4"], "qd-join.json: it is a pipe")
    (frames / "qd-join.json").unlink()
    _sparse(frames / "qd-join.json", 70 << 20)
    refused(capsys, tmp_path, ["--join", frames, "--out", tmp_path / "m.mp4"], f"more than the {64 << 20} allowed")


def test_a_farm_chunks_plan_that_is_a_fifo_is_refused_without_waiting(tmp_path):
    bundle = tmp_path / "bundle"
    assert run("--program", "reset", "--farm-bundle", bundle, "--out", "m.mp4") == 0
    os.mkfifo(tmp_path / "plan.json")
    command = [sys.executable, bundle / "qd" / "farm_chunk.py", bundle / "scene.blend", "1-2", tmp_path / "out"]
    result = subprocess.run([*command, tmp_path / "plan.json"], capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and "plan.json: it is a pipe" in result.stderr, result.stderr
    assert not (tmp_path / "out").exists()


# --- recordings no encoder keeps ---------------------------------------------------------------


def _wave(path, rate, seconds, width=2):
    with wave.open(str(path), "wb") as out:
        out.setnchannels(1)
        out.setsampwidth(width)
        out.setframerate(rate)
        out.writeframes(b"\0" * width * round(rate * seconds))
    return path


@pytest.mark.parametrize("rate", [1, 100, 7999, 400_000])
def test_a_recording_at_a_rate_no_encoder_keeps_is_refused_naming_the_recording(tmp_path, capsys, rate):
    voice = _wave(tmp_path / "voice.wav", rate, 2.0)
    message = refused(
        capsys,
        tmp_path,
        ["--audio", voice, "--out", tmp_path / "m.mp4"],
        f"--audio {voice}: its sample rate is {rate} Hz",
    )
    assert "--program" not in message


def test_a_recording_longer_than_any_movie_is_refused_naming_the_recording(tmp_path, capsys):
    voice = _wave(tmp_path / "voice.wav", 8000, 1300.0, width=1)  # 21:40 at 8 kHz, 8-bit: 10 MB
    refused(
        capsys,
        tmp_path,
        ["--fps", "30", "--audio", voice, "--out", tmp_path / "m.mp4"],
        f"--audio {voice}: the recording lasts 1300 s, longer than the 1200 s a movie may last (36000 frames at 30 fps)",
    )
    args = render_movie.parse_arguments(
        [*TINY, "--audio", str(_wave(tmp_path / "ok.wav", 8000, 1.0)), "--out", str(tmp_path / "m.mp4")]
    )
    assert args.audio_seconds == 1.0  # 8 kHz, the lowest rate taken


# --- names and paths ---------------------------------------------------------------------------

NOT_UTF8 = os.fsdecode(b"\xff")


@pytest.mark.parametrize(
    "option, name",
    [
        ("--out", f"m{NOT_UTF8}.mp4"),
        ("--out", f"s{NOT_UTF8}.png"),
        ("--out", f"frames{NOT_UTF8}"),
        ("--out", f"t{NOT_UTF8}.html"),
        ("--out", f"d{NOT_UTF8}/m.mp4"),
        ("--save-blend", f"s{NOT_UTF8}.blend"),
        ("--farm-bundle", f"b{NOT_UTF8}"),
        ("--narration", f"n{NOT_UTF8}.vtt"),
        ("--audio", f"v{NOT_UTF8}.wav"),
    ],
)
def test_a_path_with_a_byte_that_is_not_utf8_is_refused_naming_the_byte(tmp_path, capsys, option, name):
    path = tmp_path / name
    if option in ("--narration", "--audio"):
        path.write_bytes(b"")
    arguments = [option, path] + (["--out", tmp_path / "m.png"] if option != "--out" else [])
    arguments += ["--out", tmp_path / "m.mp4"] if option == "--farm-bundle" else []
    refused(capsys, tmp_path, arguments, option, "\\xff", "not UTF-8")


def test_a_working_folder_that_is_not_utf8_is_refused_for_a_relative_path(tmp_path, capsys, monkeypatch):
    folder = tmp_path / f"d{NOT_UTF8}"
    folder.mkdir()
    monkeypatch.chdir(folder)
    refused(capsys, tmp_path, ["--out", "m.png"], "--out b'm.png'", "\\xff", "not UTF-8")


def default_out(*arguments):
    return str(render_movie.parse_arguments([*map(str, arguments)]).out)


def test_the_default_movie_is_named_after_the_preset_or_the_program(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert default_out() == "renders/qd.mp4"  # the tour, as the README says
    assert default_out("--program", "default") == "renders/qd.mp4"
    assert default_out("--program", "fig3") == "renders/fig3.mp4"
    assert default_out("--program", "i j -k") == "renders/i_j_-k.mp4"
    assert default_out("--program", "i  j   -k") == "renders/i_j_-k.mp4"  # the same program
    assert default_out("--program", "hold:k:720 pause:0.5") == "renders/hold-k-720_pause-0.5.mp4"
    captioned = default_out("--program", 'i "the tag flips" j')
    other = default_out("--program", 'i "the tag turns" j')
    assert captioned.startswith("renders/i_j-") and other.startswith("renders/i_j-") and captioned != other
    long = default_out("--program", "i j k " * 300)
    assert len(Path(long).name) <= 40 + 9 + 4 and long != default_out("--program", "i j k " * 299)
    (tmp_path / "lesson-frames").mkdir()
    assert default_out("--join", "lesson-frames") == "renders/lesson-frames.mp4"
    assert not (tmp_path / "renders").exists()  # named, not made


def test_a_run_without_out_keeps_the_tour_another_program_made(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "renders").mkdir()
    for name in ("qd.mp4", "qd.vtt", "qd.srt"):
        (tmp_path / "renders" / name).write_bytes(b"the tour, rendered before")
    assert render_movie.main(TINY) == 0
    assert sorted(os.listdir(tmp_path / "renders")) == ["captions", "i.mp4", "qd.mp4", "qd.srt", "qd.vtt"]
    assert sorted(os.listdir(tmp_path / "renders" / "captions")) == ["i.srt", "i.vtt"]
    assert (tmp_path / "renders" / "qd.mp4").read_bytes() == b"the tour, rendered before"


def test_run_sh_movie_resolves_paths_against_the_callers_folder(tmp_path):
    _narration(tmp_path)
    command = ["bash", REPO / "scripts" / "run.sh", "movie", *TINY, "--narration", "lesson.vtt"]
    result = subprocess.run([*command, "--out", "movie.mp4"], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert result.returncode == 0, result.stderr
    (cue,) = captions.parse_subtitles((tmp_path / "captions" / "movie.vtt").read_text(encoding="utf-8"))
    assert cue.text == "the tag & its belt" and (tmp_path / "movie.mp4").stat().st_size > 0
    result = subprocess.run(command, capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert result.returncode == 0, result.stderr
    assert sorted(os.listdir(tmp_path / "renders")) == ["captions", "i.mp4"]  # in the caller's renders/


# --- messages quote long texts in part ----------------------------------------------------------


@pytest.mark.parametrize(
    "arguments",
    [
        ["--program", '"' + "c" * 10_000 + '" i'],
        ["--program", "pause:" + "1" * 10_000],
        ["--program", "x" * 19_000],
        ["--program", "hold:k:" + "7" * 10_000],
        ["--resolution", "1" * 10_000],
        ["--frames", "1" * 10_000, "--out", "f"],
        ["--still-frame", "x" * 10_000, "--out", "s.png"],
    ],
    ids=["caption", "pause", "token", "hold", "resolution", "frames", "still frame"],
)
def test_a_message_quotes_a_long_text_in_part(tmp_path, capsys, monkeypatch, arguments):
    monkeypatch.chdir(tmp_path)
    assert render_movie.main([*TINY, *arguments]) == 2
    message = one_line(capsys)
    assert len(message) < 1000 and max(len(run[0]) for run in re.finditer(r"(.)\1*", message)) <= 40, message[:200]
