"""What the safe writes ask of the system, tried on the system the tests run on (Linux, and Windows
under Wine: scripts/windows_wine.sh): locks held by open files in other processes, lock files
removed only once closed, liveness asked without a signal, files another program holds open,
the names Windows cannot hold, the longest path, links told from files, a folder swapped where
two names cannot be swapped in one step, and signals held while outputs are renamed."""

import contextlib
import ctypes
import os
import signal
import stat
import subprocess
import sys
import types

import pytest

from qd_addon import safe_write, system
from tests.pipeline.conftest import WINDOWS, run_in_another_process, snapshot, stop, temporaries

HOLD = """
import pathlib, sys
from qd_addon import safe_write
with safe_write.claimed(pathlib.Path(sys.argv[1]), shared=sys.argv[2] == "shared"):
    print("held", flush=True)
    sys.stdin.read()
"""


def holder(path, shared=False):
    """Another process holding ``path``'s claim until its stdin is closed."""
    process = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(path), "shared" if shared else "whole"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    assert process.stdout.readline() == "held\n"
    return process


def test_a_lock_is_held_by_its_open_file_in_another_process_and_released_when_it_closes(tmp_path):
    out = tmp_path / "m.mp4"
    other = holder(out)
    with pytest.raises(safe_write.OutputInUse), safe_write.claimed(out):
        pass
    other.communicate("")  # its file closed as it leaves
    assert temporaries(tmp_path) == []
    with safe_write.claimed(out):
        assert temporaries(tmp_path) == [".qd-lock.m.mp4"]
    assert temporaries(tmp_path) == []


def test_shared_claims_hold_together_and_the_last_to_let_go_removes_the_lock(tmp_path):
    """The first holder to let go leaves the file the other holds open (Windows removes no open
    file; POSIX must not either, or the other's lock would be on a name no longer there)."""
    frames = tmp_path / "f"
    other = holder(frames, shared=True)
    with safe_write.claimed(frames, shared=True):
        with pytest.raises(safe_write.OutputInUse), safe_write.claimed(frames):
            pass
    assert temporaries(tmp_path) == [".qd-lock.f"]  # still the other's
    other.communicate("")
    assert temporaries(tmp_path) == []


def test_a_lock_file_held_open_is_removed_by_nobody_else(tmp_path):
    """A lock another run holds: a run sweeping for dead runs' locks leaves it, on either system,
    and on Windows the system itself refuses to remove it while it is open."""
    out = tmp_path / "m.mp4"
    other = holder(out)
    try:
        safe_write.remove_dead_temporaries(tmp_path)
        assert temporaries(tmp_path) == [".qd-lock.m.mp4"]
        if WINDOWS:
            with pytest.raises(PermissionError) as refused:
                os.remove(tmp_path / ".qd-lock.m.mp4")
            assert refused.value.winerror == 32  # ERROR_SHARING_VIOLATION
    finally:
        other.communicate("")
    assert temporaries(tmp_path) == []


CHILD = """
import pathlib, signal, sys, time
signal.signal(signal.SIGINT, lambda *_: (print("interrupted", flush=True), sys.exit(130)))
print("ready", flush=True)
for _ in range(1200):  # a minute at most, until the file sys.argv[1] is made
    if pathlib.Path(sys.argv[1]).exists():
        break
    time.sleep(0.05)
print("done", flush=True)
"""


def _child(tmp_path):
    """CHILD in another process (``run_in_another_process``: on Windows it takes Ctrl+C as a
    console's process does), ready; it ends when the file ``tmp_path``/end is made."""
    script = tmp_path / "child.py"
    script.write_text(CHILD, encoding="utf-8")
    child = run_in_another_process(script, tmp_path / "end", stdout=subprocess.PIPE, text=True)
    assert child.stdout.readline() == "ready\n"
    return child


def test_a_process_is_asked_whether_it_lives_without_being_sent_anything(tmp_path):
    """On Windows ``os.kill(pid, 0)`` would send CTRL_C_EVENT (0): the child would say so."""
    child = _child(tmp_path)
    assert all(system.alive(child.pid) for _ in range(5))
    (tmp_path / "end").touch()
    out, _ = child.communicate(timeout=60)
    assert (child.returncode, out) == (0, "done\n")
    assert not system.alive(child.pid)


def test_the_child_above_would_have_told_a_ctrl_c(tmp_path):
    """The reference for the test above: the same child, sent Ctrl+C (SIGINT), says so."""
    child = _child(tmp_path)
    stop(child)
    out, _ = child.communicate(timeout=60)
    assert (child.returncode, out) == (130, "interrupted\n")


OPEN = "import sys; stream = open(sys.argv[1], 'rb'); print('open', flush=True); sys.stdin.read()"


def test_a_file_another_program_holds_open_is_refused_where_the_system_cannot_replace_it(tmp_path, capsys):
    """Windows replaces no file that a program holds open (as players and viewers hold them):
    refused before any work, exit 2 and one line. POSIX replaces it: the run writes."""
    from qd_addon.pipeline import render

    out = tmp_path / "s.png"
    out.write_bytes(b"a previous still")
    viewer = subprocess.Popen(
        [sys.executable, "-c", OPEN, str(out)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    try:
        assert viewer.stdout.readline() == "open\n"
        assert system.in_use(out) == WINDOWS
        status = render.main(["--resolution", "64x36", "--program", "i", "--out", str(out)])
        error = capsys.readouterr().err.strip().splitlines()
        if WINDOWS:
            assert status == 2 and error == [
                f"render_movie.py: error: {out} is open in another program, and Windows replaces no open file: close it"
            ]
            assert out.read_bytes() == b"a previous still" and temporaries(tmp_path) == []
        else:
            assert status == 0 and out.read_bytes().startswith(safe_write.PNG_SIGNATURE)
    finally:
        viewer.communicate("")


def test_outputs_renamed_together_are_all_kept_if_one_is_held_open_at_the_end(tmp_path):
    """A file opened by another program after the checks, before the renames: on Windows nothing
    is renamed (WriteFailed names it); POSIX renames both."""
    first, second = tmp_path / "a.vtt", tmp_path / "a.srt"
    for path in (first, second):
        path.write_text("previous")
    viewer = None
    try:
        with pytest.raises(safe_write.WriteFailed) if WINDOWS else contextlib.nullcontext(), safe_write.together():
            for path in (first, second):
                with safe_write.writing(path) as partial:
                    partial.write_text("new")
                    safe_write.replace(partial, path)
            viewer = subprocess.Popen(
                [sys.executable, "-c", OPEN, str(second)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
            )
            assert viewer.stdout.readline() == "open\n"
    finally:
        if viewer is not None:
            viewer.communicate("")
    expected = "previous" if WINDOWS else "new"
    assert [path.read_text() for path in (first, second)] == [expected, expected]
    assert temporaries(tmp_path) == []


# Microsoft's "Naming Files, Paths, and Namespaces": reserved names (with any extension), the
# characters < > : " / \ | ? * and 1 to 31, and no name ending in a space or a period.
REFUSED = [
    "CON",
    "con.mp4",
    "PRN.txt",
    "AUX",
    "NUL.tar.gz",
    "nul",
    "COM1.png",
    "com9",
    "LPT1",
    "lpt9.html",
    "COM0",
    "LPT0.mp4",
    "COM\u00b9.mp4",
    "NUL .txt",
    "a:b.mp4",
    "a<b",
    "a>b",
    'a"b',
    "a|b",
    "a?b.png",
    "a*b",
    "a\\b",
    "tab\there",
    "line\nbreak",
    "end.",
    "end ",
]
ACCEPTED = ["m.mp4", "CONSOLE.mp4", "COM10.png", "LPTX", "com", "nul-and-void.txt", "a%d #c## {x}", ".qd", "ü.mp4"]


@pytest.mark.parametrize("name", REFUSED)
def test_names_windows_cannot_hold_are_refused(name):
    assert safe_write.name_problem(name) is not None


@pytest.mark.parametrize("name", ACCEPTED)
def test_names_windows_holds_are_accepted(name):
    assert safe_write.name_problem(name) is None


def test_what_this_system_cannot_hold_as_named_is_refused(tmp_path):
    """For real: every name of both lists that this system does not keep as it is given (it
    fails, or the folder then lists another name: Windows drops a final dot, takes CON for the
    console) is refused, and every accepted name is kept. On POSIX only '/' and NUL fail: the
    refusals are for Windows' sake."""
    for n, name in enumerate(REFUSED + ACCEPTED):
        folder = tmp_path / str(n)
        folder.mkdir()
        try:
            (folder / name).write_bytes(b"x")
            kept = os.listdir(folder) == [name]
        except OSError:
            kept = False
        assert kept or safe_write.name_problem(name) is not None, name
        assert kept or name not in ACCEPTED, name


def test_only_the_names_a_run_would_make_are_checked(tmp_path):
    (tmp_path / "made").mkdir()
    safe_write.check_names(tmp_path / "made" / "x.mp4")
    with pytest.raises(ValueError, match=r"the name 'a\?b' holds '\?'"):
        safe_write.check_names(tmp_path / "a?b" / "c" / "x.mp4")  # a folder to make
    with pytest.raises(ValueError, match="'CON.mp4' is CON, a device on Windows"):
        safe_write.check_names(tmp_path / "made" / "CON.mp4")


def test_the_longest_path_is_the_systems():
    """Windows: MAX_PATH (260 with its NUL, a folder 12 less) unless long paths are enabled for
    the process, as Windows itself says (a Windows before 10's 1607, and Wine, has no such
    setting: none are); POSIX: PATH_MAX less its NUL."""
    if WINDOWS:
        enabled = getattr(ctypes.WinDLL("ntdll"), "RtlAreLongPathsEnabled", lambda: False)()
        assert system.path_limit() == ((32_767, 32_767) if enabled else (259, 247))
        assert system.path_length("C:\\\U0001f600") == 5  # UTF-16 code units: the emoji is two
    else:
        longest = os.pathconf("/", "PC_PATH_MAX") - 1
        assert system.path_limit("/") == (longest, longest)
        assert system.path_length("/\u00fc") == 3  # bytes


def test_every_path_a_run_makes_is_held_to_the_systems_limit(tmp_path):
    """A file's longest path is its lock's (nine characters more than its name); a folder's is its
    lock, its name aside (eight more, held to Windows' lower limit for folders) or a name in it."""
    limit, folder_limit = system.path_limit(tmp_path)
    depth = max(0, -(-(limit - system.path_length(tmp_path) - 230) // 201))  # names left within 255
    folder = tmp_path.joinpath(*["d" * 200] * depth)
    base = system.path_length(folder) + 1  # the folder and a separator
    name = "m" * (limit - base - len(safe_write.LOCK) - 4) + ".mp4"
    safe_write.check_lengths(folder / name)
    with pytest.raises(ValueError, match=f"paths of {limit + 1} characters there, past the system's {limit}:"):
        safe_write.check_lengths(folder / ("m" + name))
    aside, lock = folder_limit - base - len(safe_write.ASIDE), limit - base - len(safe_write.LOCK)
    name = "f" * min(aside, lock)
    inner = limit - (base + len(name)) - 1
    safe_write.check_lengths(folder / name, folder=True, inner=inner)
    with pytest.raises(ValueError, match=f"past the system's {folder_limit if aside < lock else limit}:"):
        safe_write.check_lengths(folder / ("f" + name), folder=True)
    with pytest.raises(ValueError, match=f"paths of {limit + 1} characters there, past the system's {limit}:"):
        safe_write.check_lengths(folder / name, folder=True, inner=inner + 1)


def _stat(mode, attributes=0, tag=0):
    return types.SimpleNamespace(st_mode=mode, st_file_attributes=attributes, st_reparse_tag=tag)


@pytest.mark.parametrize(
    "found, link, what",
    [
        (_stat(stat.S_IFREG), False, "a file"),
        (_stat(stat.S_IFDIR), False, "a folder"),
        (_stat(stat.S_IFLNK), True, "a symbolic link"),
        (_stat(stat.S_IFLNK, 0x400, 0xA000000C), True, "a symbolic link"),  # Windows' IO_REPARSE_TAG_SYMLINK
        (_stat(stat.S_IFDIR, 0x400 | 0x10, 0xA0000003), True, "a junction (a link)"),  # IO_REPARSE_TAG_MOUNT_POINT
        (_stat(stat.S_IFREG, 0x400, 0x9000001A), False, "a file"),  # a file kept in the cloud (OneDrive)
        (_stat(stat.S_IFREG, 0x400, 0), True, "a link (a reparse point)"),  # a reparse point opened itself: fstat
    ],
)
def test_links_are_told_from_files_on_either_system(found, link, what):
    """Stat records as Windows' (with reparse points) and POSIX's give them: Wine makes no link,
    so Windows' are written out here (Microsoft's documented tags)."""
    assert system.is_link_stat(found) is link
    assert safe_write._what(found) == what


def test_a_folder_is_swapped_through_a_name_aside_where_two_names_cannot_be_swapped(tmp_path, monkeypatch):
    """Windows swaps no two names in one step (there ``exchange`` is always False); here it is
    made so on Linux too. The previous folder is renamed aside, the new one in; a failure of the
    second rename puts the previous back."""
    monkeypatch.setattr(system, "exchange", lambda first, second: False)
    out = tmp_path / "f"
    out.mkdir()
    (out / "frame_0001.png").write_bytes(b"previous")
    with safe_write.claimed(out), safe_write.writing(out, folder=True) as partial:
        (partial / "frame_0001.png").write_bytes(b"new")
        safe_write.replace(partial, out)
    assert snapshot(out) == {"frame_0001.png": b"new"} and temporaries(tmp_path) == []

    renames = []

    def second_fails(source, target):
        renames.append((source, target))
        if len(renames) == 2:
            raise OSError(13, "Permission denied", str(target))
        return os.replace(source, target)

    monkeypatch.setattr(safe_write.os, "rename", second_fails)
    with pytest.raises(safe_write.WriteFailed, match="Permission denied"):
        with safe_write.claimed(out), safe_write.writing(out, folder=True) as partial:
            (partial / "frame_0001.png").write_bytes(b"newer")
            safe_write.replace(partial, out)
    assert len(renames) == 3  # aside, in (failed), back
    assert snapshot(out) == {"frame_0001.png": b"new"} and temporaries(tmp_path) == []


def test_a_swap_left_half_way_by_a_process_that_died_is_finished_by_the_next_claim(tmp_path):
    out, aside = tmp_path / "f", tmp_path / ".qd-old.f"
    aside.mkdir()
    (aside / "frame_0001.png").write_bytes(b"previous")  # died after renaming it aside
    with safe_write.claimed(out):
        assert snapshot(out) == {"frame_0001.png": b"previous"}
    aside.mkdir()
    (aside / "frame_0001.png").write_bytes(b"older")  # died after renaming the new one in
    with safe_write.claimed(out):
        assert not aside.exists() and snapshot(out) == {"frame_0001.png": b"previous"}
    assert temporaries(tmp_path) == []


# POSIX blocks the signals; Windows, which has no signal mask, defers them (tried on POSIX too)
HOLDING = ["signal mask", "deferred"] if hasattr(signal, "pthread_sigmask") else ["deferred"]


@pytest.mark.parametrize("holding", HOLDING)
def test_a_signal_during_the_renames_waits_until_they_are_done(monkeypatch, holding):
    if holding == "deferred":
        monkeypatch.delattr(signal, "pthread_sigmask", raising=False)
    events = []

    def handler(number, _frame):
        events.append("handled")

    previous = signal.signal(signal.SIGINT, handler)
    try:
        with safe_write.signals_held():
            signal.raise_signal(signal.SIGINT)
            events.append("renamed")
        events.append("after")
        assert signal.getsignal(signal.SIGINT) is handler
    finally:
        signal.signal(signal.SIGINT, previous)
    assert events == ["renamed", "handled", "after"]


def test_text_outputs_are_the_same_bytes_on_every_system(tmp_path):
    """Subtitles and a folder's join plan end their lines with LF on Windows too (a text file
    Python writes there ends them with CRLF): a plan one system wrote reads as its own on another."""
    from qd_addon.pipeline import output
    from qd_addon.presentation import captions

    cues = [captions.Cue(0, 1000, "q = 1"), captions.Cue(1000, 2000, "i j = k")]
    written = output.write_subtitles(tmp_path / "m.mp4", cues)
    assert [path.read_bytes() for path in written] == [
        captions.webvtt(cues).encode("utf-8"),
        captions.srt(cues).encode("utf-8"),
    ]
    assert all(b"\r" not in path.read_bytes() and b"00:00:01" in path.read_bytes() for path in written)
    output.write_join_plan(tmp_path, '{"format": "qd join plan 1"}\n')
    assert (tmp_path / output.JOIN_PLAN).read_bytes() == b'{"format": "qd join plan 1"}\n'
