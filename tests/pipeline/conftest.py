"""Fixtures for the render pipeline's tests."""

import ctypes
import errno
import os
import shutil
import signal
import subprocess
import sys
import wave
from pathlib import Path

import bpy
import numpy as np
import pytest

from qd_addon.blender import lookup
from qd_addon.pipeline import regions


@pytest.fixture(autouse=True)
def registered(addon):
    yield addon


def read_png(path):
    """An image's pixels (height, width, 4) through Blender's own reader."""
    return regions.read_pixels(path).astype(np.float64)


@pytest.fixture
def small_disk(tmp_path):
    """A real 2 MB file system (tmpfs), unmounted at the end. Mounting needs root, as the real-binary
    and Windows suites do (CI runs as root); where it is refused the test fails, saying why, rather
    than skipping. Where the tests cannot mount one (Windows), QD_SMALL_DISK names an empty one
    that their runner mounted (scripts/windows_wine.sh), emptied again at the end."""
    given = os.environ.get("QD_SMALL_DISK")
    if given:
        disk = Path(given)
        assert not any(disk.iterdir()), f"QD_SMALL_DISK {disk} is not empty"
        yield disk
        for entry in disk.iterdir():
            if entry.is_dir():
                shutil.rmtree(entry)
            else:
                entry.unlink()
        return
    disk = tmp_path / "disk"
    disk.mkdir()
    mounted = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(disk)], capture_output=True, text=True
    )
    if mounted.returncode != 0:
        pytest.fail(f"cannot mount a small tmpfs (needs root, or QD_SMALL_DISK): {mounted.stderr.strip()}")
    yield disk
    subprocess.run(["umount", str(disk)], check=True)


WINDOWS = sys.platform == "win32"
# How a user stops a run in another process, and the status it then exits with: SIGINT (Ctrl+C)
# and SIGTERM on POSIX; on Windows, where no signal reaches another process, Ctrl+C in its console.
STOPS = {signal.SIGINT: 130} if WINDOWS else {signal.SIGINT: 130, signal.SIGTERM: 143}
TERMINATE = signal.SIGINT if WINDOWS else signal.SIGTERM  # what a service manager would send


def run_in_another_process(script, *arguments, prelude="", **options):
    """``subprocess.Popen`` of ``script`` with ``arguments`` in another process of this Python,
    as ``python script arguments`` runs it, after the code ``prelude``; ``stop`` stops it as its
    user would. On Windows it runs in a process group of its own, so that Ctrl+C reaches it alone,
    handling Ctrl+C as a process started at a console does (a new group starts ignoring it), on a
    console (Wine gives a process without a window one that takes no Ctrl+C: one is made)."""
    if WINDOWS:
        kernel32 = ctypes.WinDLL("kernel32", use_last_error=True)
        if not kernel32.GetConsoleWindow():
            kernel32.FreeConsole()
            assert kernel32.AllocConsole(), ctypes.get_last_error()
        prelude = "import ctypes; ctypes.windll.kernel32.SetConsoleCtrlHandler(None, False)\n" + prelude
        options["creationflags"] = subprocess.CREATE_NEW_PROCESS_GROUP
    code = f"import runpy, sys\n{prelude}\nsys.argv = sys.argv[1:]\nrunpy.run_path(sys.argv[0], run_name='__main__')"
    return subprocess.Popen([sys.executable, "-c", code, str(script), *map(str, arguments)], **options)


def stop(process, number=signal.SIGINT):
    """Send ``process`` (from ``run_in_another_process``) the signal ``number`` (one of STOPS): on Windows Ctrl+C."""
    if WINDOWS:
        assert number == signal.SIGINT, "Windows sends another process only Ctrl+C"
        os.kill(process.pid, signal.CTRL_C_EVENT)
    else:
        process.send_signal(number)


def fill(disk, leave=0):
    """Fill ``disk`` with a file until writes fail for want of space, then free ``leave`` bytes."""
    page = b"\0" * 4096
    descriptor = os.open(disk / "filler", os.O_WRONLY | os.O_CREAT)
    try:
        for _ in range(shutil.disk_usage(disk).total // len(page) + 1):
            try:
                os.write(descriptor, page)
            except OSError as error:
                assert error.errno == errno.ENOSPC
                break
        if leave:  # Wine refuses to set a full disk's file to its own size
            os.ftruncate(descriptor, os.fstat(descriptor).st_size - leave)
    finally:
        os.close(descriptor)


def snapshot(path):
    """A file's bytes, or a folder's {name: bytes}: to compare a previous output before and after."""
    if path.is_dir():
        return {entry.name: entry.read_bytes() for entry in sorted(path.iterdir())}
    return path.read_bytes()


def temporaries(folder):
    """The run-owned names (temporaries and locks) left in ``folder``."""
    return sorted(entry.name for entry in folder.iterdir() if entry.name.startswith(".qd-"))


def tag_moves(scene, animated):
    """Whether the lead tag, as Blender evaluates it, moved into each frame of the scene (the
    first: False): moved[n] for the frame shown at n / fps seconds."""
    tag = lookup.tag_of(animated.belts[0])
    matrices = []
    for frame in range(scene.frame_start, scene.frame_end + 1):
        scene.frame_set(frame)
        matrices.append(np.array(tag.matrix_world))
    return np.concatenate([[False], np.abs(np.diff(matrices, axis=0)).max(axis=(1, 2)) > 1e-7])


def motion_starts(moved):
    """The frames (from 0) where the tag starts to move after standing still."""
    return [n for n in range(1, len(moved)) if moved[n] and not moved[n - 1]]


TONE_RATE = 22050


def tone(path, seconds, rate=TONE_RATE, hertz=440.0):
    """A recording: a sine tone of ``seconds`` at ``rate`` samples a second, 16-bit mono WAV; its samples."""
    samples = (0.3 * 32767 * np.sin(2 * np.pi * hertz * np.arange(round(seconds * rate)) / rate)).astype(np.int16)
    write_wav(path, samples, rate)
    return samples


def write_wav(path, samples, rate):
    """16-bit mono ``samples`` at ``rate`` samples a second as the WAV file ``path``."""
    with wave.open(str(path), "wb") as out:
        out.setnchannels(1)
        out.setsampwidth(2)
        out.setframerate(rate)
        out.writeframes(samples.astype(np.int16).tobytes())


def sound_track(movie, rate=TONE_RATE):
    """A movie's sound as 16-bit mono samples at ``rate``, decoded by imageio-ffmpeg's ffmpeg."""
    import imageio_ffmpeg

    command = [imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", "-i", str(movie), "-vn", "-ac", "1", "-ar", str(rate)]
    raw = subprocess.run([*command, "-f", "s16le", "-"], capture_output=True, check=True).stdout
    return np.frombuffer(raw, dtype=np.int16)


def loudness(samples):
    return float(np.sqrt(np.mean(np.square(samples, dtype=np.float64))))


# Blender 5.3's Workbench, as the bpy module here (Mesa's software GL), renders a few pixels of a
# frame differently from one render to another, by up to 216 levels, on the edges of the text,
# the axes and the tag: up to 34 of 5,184 on a loaded machine, fewer on a quiet one, with a fixed
# hash seed too; never in 4.2 to 5.2. With Mesa rasterizing on the calling thread
# (LP_NUM_THREADS=0, set here for the tests' renders and their child processes) 1 pixel in 36
# frames, or none (which points to a read-back racing the rasterizer threads). Renders
# compared across runs allow 40 pixels there, and no more: at 64x36 a frame of a move differs
# from the one before it in 79 pixels or more, and anti-aliasing on or off in 98 %.
STRAY_PIXELS = 40 if bpy.app.version >= (5, 3, 0) else 0
if STRAY_PIXELS:
    os.environ.setdefault("LP_NUM_THREADS", "0")


def assert_same_render(actual, expected):
    """Two renders of one frame are the same image (but for 5.3's stray pixels, STRAY_PIXELS)."""
    assert actual.shape == expected.shape
    if not STRAY_PIXELS:
        np.testing.assert_array_equal(actual, expected)
        return
    differ = np.any(actual != expected, axis=-1)
    assert differ.sum() <= STRAY_PIXELS, f"{differ.sum()} of {differ.size} pixels differ"


def assert_same_movie(actual, expected):
    """Two movies' decoded frames are the same (but for 5.3's stray pixels, which the encoder,
    weighing every frame, spreads as small changes: each frame within 2 levels on average, and
    at most 1 % of its values more than 32 levels apart; measured up to 1.1 and 0.2 %)."""
    assert actual.shape == expected.shape
    if not STRAY_PIXELS:
        np.testing.assert_array_equal(actual, expected)
        return
    difference = np.abs(actual.astype(int) - expected)
    for frame, apart in enumerate(difference):
        assert apart.mean() <= 2.0 and (apart > 32).mean() <= 0.01, (frame, apart.mean(), (apart > 32).mean())
