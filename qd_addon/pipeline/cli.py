"""What the command-line tools share: exit statuses (one line and status 2 for bad input or an
output another run holds, 1 for a failure, 130 and 143 for SIGINT (Ctrl+C, on Windows too) and
SIGTERM, 149 for Windows' Ctrl+Break), the arguments under ``blender -b -P``, Blender's own log
lines kept out of the terminal, WxH sizes, images
written under a temporary name, read back and renamed when complete, and the way out of a
process. No bpy here."""

import argparse
import contextlib
import os
import re
import struct
import sys
import tempfile
import zlib

import numpy as np

from .. import safe_write

CONTROL = re.compile(r"[\x00-\x1f\x7f\u0085\u2028\u2029]")


class UsageError(Exception):
    """Bad input on the command line: reported in one line, exit status 2."""


class Parser(argparse.ArgumentParser):
    """argparse, its errors raised as UsageError instead of printing the usage and exiting."""

    def error(self, message):
        raise UsageError(message)


def run(program, main, argv):
    """``main(argv)`` as a command: its status (0 unless it returns another), 2 with one line for
    a UsageError or an output in use, 1 with one line for any other failure (under ``blender -b
    -P`` an escaping error would exit 0); SIGINT and SIGTERM stop it with 130 and 143, and
    Windows' Ctrl+C and Ctrl+Break with 130 and 149 (importing bpy swallows SIGINT, so the
    handlers are set here, after the imports). Whatever happens, the
    run's temporaries are removed."""
    previous = safe_write.stop_on_signals(program)
    try:
        return main(argv) or 0
    except (UsageError, safe_write.OutputInUse, safe_write.NotOurs) as error:
        print(one_line(f"{program}: error: {error}"), file=sys.stderr)
        return 2
    except safe_write.WriteFailed as error:
        print(one_line(f"{program}: failed: cannot write {error}"), file=sys.stderr)
        return 1
    except Exception as error:
        print(one_line(f"{program}: failed: {type(error).__name__}: {error}"), file=sys.stderr)
        return 1
    finally:
        safe_write.discard_all()
        safe_write.restore_signals(previous)


@contextlib.contextmanager
def quiet(verbose):
    """Blender's own log lines (a line a frame written, the GPU's warnings) kept out of the
    terminal unless ``verbose``: file descriptors 1 and 2 go to a scratch file for the block,
    while Python's own output (progress, errors) still reaches the terminal."""
    if verbose:
        yield
        return
    sys.stdout.flush()
    sys.stderr.flush()
    saved = {fd: os.dup(fd) for fd in (1, 2)}
    streams = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = (_onto(stream, saved) for stream in streams)
    with tempfile.TemporaryFile() as log:
        for fd in saved:
            os.dup2(log.fileno(), fd)
        try:
            yield
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            for fd, copy in saved.items():
                os.dup2(copy, fd)
                os.close(copy)
            for stream, original in zip((sys.stdout, sys.stderr), streams):
                if stream is not original:
                    stream.close()
            sys.stdout, sys.stderr = streams


def _onto(stream, saved):
    """A Python stream writing to the file descriptor 1 or 2 moved onto its saved copy; any
    other stream (a test's capture) as it is."""
    try:
        fd = stream.fileno()
    except (AttributeError, OSError, ValueError):
        return stream
    return os.fdopen(os.dup(saved[fd]), "w", buffering=1) if fd in saved else stream


def one_line(text):
    """``text`` on one line whatever the names in it hold: control characters (a newline in a
    file's name) written as Python writes them in a string, \\n."""
    return CONTROL.sub(lambda match: repr(match.group())[1:-1], text)


def command_line_arguments():
    """The arguments after '--' inside Blender (blender -b -P script -- options); the script's own
    arguments under a plain Python."""
    bpy = sys.modules.get("bpy")
    if "--" in sys.argv:
        return sys.argv[sys.argv.index("--") + 1 :]
    return [] if bpy is not None and bpy.app.binary_path else sys.argv[1:]


def end_bpy_module_process(status):
    """Under the bpy module, end the process now with ``status``, after flushing its output.

    The bpy modules of Blender 4.2 and 4.5 crash or hang in the interpreter's teardown once an
    add-on property with an update callback has been registered (reproduced with a
    one-property PropertyGroup, registered and unregistered again), which replaces the status
    or never exits; Blender itself (``bpy.app.binary_path`` set) exits its own way. A crash
    cannot be checked for beforehand, so every bpy module process leaves without the
    teardown. Returns (doing nothing) anywhere else.
    """
    bpy = sys.modules.get("bpy")
    if bpy is not None and not bpy.app.binary_path:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)


def exit_with(status):
    """Exit with ``status``: at once under the bpy module (``end_bpy_module_process``)."""
    end_bpy_module_process(status)
    sys.exit(status)


def resolution(text, example="1280x720", low=16, high=8192):
    """'WxH' as (width, height); UsageError naming the text otherwise."""
    try:
        width, height = (int(part) for part in text.lower().split("x"))
    except ValueError:
        raise UsageError(
            f"--resolution must be WxH such as {example}, got {text[:40]!r}{'...' if len(text) > 40 else ''}"
        ) from None
    if not (low <= width <= high and low <= height <= high):
        raise UsageError(f"--resolution {text}: width and height must be between {low} and {high}")
    return width, height


def png_path(path):
    """``path`` if it names a .png file (not a folder) that this system can write (its names and
    length: ``safe_write.check_names``, ``check_lengths``); UsageError naming it otherwise."""
    if path.suffix.lower() != ".png" or path.is_dir():
        raise UsageError(f"--out {path}: expected a .png file")
    try:
        safe_write.check_names(path)
        safe_write.check_lengths(path)
    except ValueError as error:
        raise UsageError(f"--out {error}") from None
    return path


def write_png(path, rgb):
    """Write an (h, w, 3) RGB or (h, w, 4) RGBA image with values in [0, 1] as an 8-bit PNG
    (row 0 at the top), with zlib and struct only."""
    pixels = np.clip(np.round(np.asarray(rgb, dtype=float) * 255.0), 0, 255).astype(np.uint8)
    if pixels.ndim != 3 or pixels.shape[2] not in (3, 4) or 0 in pixels.shape:
        raise ValueError(f"an image must have shape (height, width, 3 or 4), got {pixels.shape}")
    height, width, channels = pixels.shape
    rows = np.concatenate([np.zeros((height, 1), np.uint8), pixels.reshape(height, -1)], axis=1)

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", width, height, 8, 2 if channels == 3 else 6, 0, 0, 0)
    with open(path, "wb") as stream:
        stream.write(
            b"\x89PNG\r\n\x1a\n"
            + chunk(b"IHDR", header)
            + chunk(b"IDAT", zlib.compress(rows.tobytes(), 6))
            + chunk(b"IEND", b"")
        )


def write_png_atomically(path, rgb):
    """Write the PNG under a temporary name beside ``path``, read it back whole, then rename it
    into place, holding ``path``'s lock; WriteFailed naming the path and the cause otherwise (the
    previous file is kept)."""
    with safe_write.claimed(path), safe_write.writing(path) as partial:
        write_png(partial, rgb)
        safe_write.check_png(partial, np.shape(rgb)[1::-1])
        safe_write.replace(partial, path)
