"""A lesson rendered by a Blender of its own, in the background, for Render Lesson: the process's
command line, its progress read from its output, its graceful stop and what it leaves.

Render Lesson never renders in the user's Blender: the pipeline builds its scenes from an empty
file (``scene.build_scene`` reads the home file), which would replace the open file, unsaved work
and undo history included, and rendering there would hold the interface. The child is the same
Blender (``bpy.app.binary_path``) in the background with factory settings (neither the user's
startup file nor their other add-ons: the scene is built as ``blender --command qd render``
builds it, whatever the preferences hold), or under the bpy module, which has no binary, the same
Python. It imports this package from where it is installed, so it needs no repository and not the
extension enabled in the saved preferences, and it finds the extension's wheels (imageio-ffmpeg)
where Blender puts them, on the extensions' site-packages.

The child stops when its standard input closes: the parent closes it to cancel (and the system
closes it if the parent dies), and the child stops as SIGINT stops a run (``cli.run``: its
temporaries removed, the previous outputs kept) within a frame. A process killed outright does no
cleanup on Windows, so killing is the last resort, ``STOP_SECONDS`` after the stop was asked, and
the parent then removes what the process left (``Job.clean_up``).
"""

import _thread
import contextlib
import os
import queue
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import bpy

from .. import safe_write
from . import cli, progress, render

ROOT = Path(__file__).resolve().parents[2]  # the folder holding qd_addon: the installed extension, or a checkout
STOP_SECONDS = 30.0  # a stopped child's time to finish its frame before it is terminated (then as long again, killed)
RETRY_SECONDS = 0.5  # the child asks itself to stop this often until it does (a stop asked before its handlers are set)
ERROR_LINES = 20  # lines of the child's standard error kept for the report
PHASE_LENGTH = 60  # characters in the longest line taken for a phase of the work
ENTRY = (
    "import runpy; runpy.run_path({bootstrap!r}); "  # qd_addon by its location: --python-expr names no package
    "from qd_addon.pipeline import background; background.child_main({program!r}, {every_frame!r})"
)


def child_command(argv, program, binary=None, every_frame=True):
    """The command line of a child that renders ``argv`` (the renderer's options) and names itself
    ``program`` in its messages; ``binary`` (default ``bpy.app.binary_path``) the Blender to run,
    empty for the bpy module's Python; ``every_frame``: a progress line every frame, else as in a
    log."""
    bootstrap = str(ROOT / "qd_addon" / "bootstrap.py")
    code = ENTRY.format(bootstrap=bootstrap, program=program, every_frame=every_frame)
    binary = bpy.app.binary_path if binary is None else binary
    if binary:
        return [binary, "-b", "--factory-startup", "--python-exit-code", "1", "--python-expr", code, "--", *argv]
    return [sys.executable, "-c", code, "--", *argv]


def child_main(program, every_frame=True):
    """The child's body: its output in UTF-8 a line at a time (with ``every_frame``, a progress
    line every frame), a stop when its standard input closes, then the renderer's command; exits
    with its status."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(AttributeError, ValueError):
            stream.reconfigure(encoding="utf-8", errors="backslashreplace", line_buffering=True)
    if every_frame:
        progress.LOG_INTERVAL = 0.0
    stop_when_input_closes()
    cli.exit_with(render.main(cli.command_line_arguments(), program))


def stop_when_input_closes():
    """A thread that waits for the end of standard input, then stops the run as SIGINT does (a
    simulated signal: the same on every system), asking again until the process ends (a stop
    asked before the run's handlers are set waits for them). False if there is no standard input
    to watch. It reads the descriptor itself: a thread waiting in Python's buffered reader at the
    interpreter's exit aborts the process."""
    try:
        descriptor = sys.stdin.fileno()
    except (AttributeError, OSError, ValueError):
        return False

    def watch():
        with contextlib.suppress(OSError):
            while os.read(descriptor, 4096):
                pass
        for _ in range(round(2 * STOP_SECONDS / RETRY_SECONDS)):
            if callable(signal.getsignal(signal.SIGINT)):
                _thread.interrupt_main(signal.SIGINT)
            time.sleep(RETRY_SECONDS)

    threading.Thread(target=watch, name="qd stop", daemon=True).start()
    return True


def missing_folders(path):
    """The folders above ``path`` that do not exist yet, deepest first."""
    return [folder for folder in path.parents if not folder.exists()]


class Job:
    """A child rendering ``argv`` (see the module docstring) into ``outputs`` (the paths it may
    write). ``update()`` reads what it has said; ``progress`` is then (phase, done, total) or None,
    ``phase`` the last phase it named, ``wrote`` its closing line; ``stop()`` asks it to stop.
    ``binary`` and ``every_frame`` as for ``child_command``."""

    def __init__(self, argv, program, outputs, binary=None, every_frame=True):
        self.program, self.outputs = program, [Path(path) for path in outputs]
        self.created = sorted({folder for path in self.outputs for folder in missing_folders(path)}, reverse=True)
        self.progress, self.phase, self.wrote, self.errors = None, "starting Blender", None, []
        self.stop_asked = None
        self._lines = queue.SimpleQueue()
        self.process = subprocess.Popen(
            child_command(argv, program, binary, every_frame),
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            creationflags=getattr(subprocess, "CREATE_NO_WINDOW", 0),  # no console window on Windows
        )
        self._readers = [
            threading.Thread(target=self._read, args=(stream, name), daemon=True)
            for stream, name in ((self.process.stdout, "stdout"), (self.process.stderr, "stderr"))
        ]
        for reader in self._readers:
            reader.start()

    def _read(self, stream, name):
        with stream:
            for raw in iter(stream.readline, b""):
                self._lines.put((name, raw.decode("utf-8", "replace").rstrip("\r\n")))

    @property
    def finished(self):
        """Whether the child has ended and everything it said has been read."""
        return self.process.poll() is not None and not any(reader.is_alive() for reader in self._readers)

    def update(self, timeout=0.0):
        """Take in what the child has said since the last call, waiting up to ``timeout`` seconds
        for a first line; the lines, as (stream name, text)."""
        taken = []
        with contextlib.suppress(queue.Empty):
            taken.append(self._lines.get(timeout=timeout) if timeout else self._lines.get_nowait())
            while True:
                taken.append(self._lines.get_nowait())
        for stream, line in taken:
            if stream == "stderr":
                self.errors = [*self.errors, line][-ERROR_LINES:]
                continue
            found = progress.parse_line(line)
            if found is not None:
                self.progress, self.phase = found, found[0] or self.phase
            elif line.startswith("wrote "):
                self.wrote = line
            elif (
                line[:1].islower() and len(line) <= PHASE_LENGTH
            ):  # "encoding the movie" (Blender's own lines are capitalised)
                self.phase, self.progress = line, None
        return taken

    def stop(self):
        """Ask the child to stop (its standard input closed); later calls escalate once it has had
        ``STOP_SECONDS``: terminated, then killed."""
        now = time.monotonic()
        if self.stop_asked is None:
            self.stop_asked = now
            with contextlib.suppress(OSError):
                self.process.stdin.close()
        elif self.process.poll() is None and now - self.stop_asked > 2 * STOP_SECONDS:
            self.process.kill()
        elif self.process.poll() is None and now - self.stop_asked > STOP_SECONDS:
            self.process.terminate()

    def wait(self, echo=None, stop=False):
        """Read the child until it ends (``stop``: asking it to stop, escalating as ``stop()``
        does), passing each line to ``echo(stream name, text)``; its exit status."""
        while not self.finished:
            if stop:
                self.stop()
            for stream, line in self.update(timeout=RETRY_SECONDS):
                if echo is not None:
                    echo(stream, line)
        self.update()
        return self.process.wait()

    def outcome(self):
        """(done, message) once the child has ended: its closing line, or why there is none."""
        status = self.process.poll()
        if status == 0 and self.wrote:
            return True, self.wrote
        if self.stop_asked is not None:
            return False, "cancelled: nothing was written, and every previous output is as it was"
        said = [line for line in self.errors if line.startswith(f"{self.program}: ")]
        if said:
            return False, said[-1].removeprefix(f"{self.program}: ")
        last = next((line for line in reversed(self.errors) if line.strip()), "no message")
        return False, cli.one_line(f"failed (exit status {status}): {last}")

    def clean_up(self):
        """Once the child has ended without finishing: remove what it left beside each output (its
        temporaries and locks: see ``safe_write.remove_dead_temporaries``), in a folder output
        too, and the folders made for them, if empty."""
        for path in self.outputs:
            safe_write.remove_dead_temporaries(path.parent)
            if path.is_dir() and not path.is_symlink():
                safe_write.remove_dead_temporaries(path)
        for folder in self.created:
            with contextlib.suppress(OSError):
                folder.rmdir()
