"""What the command-line tools share: one-line usage errors (exit status 2), WxH sizes, and
images written under a temporary name and renamed when complete. No bpy here."""

import argparse
import os
import struct
import sys
import tempfile
import zlib

import numpy as np


def script_arguments(argv=None):
    """A script's own arguments. Under a Blender binary (``blender -b -P script.py -- options``)
    ``sys.argv`` is Blender's command line and the script's part follows '--'; under the bpy
    module (``python script.py options``) it is everything after the script's name."""
    argv = sys.argv if argv is None else argv
    if "--" in argv:
        return argv[argv.index("--") + 1:]
    bpy = sys.modules.get("bpy")
    return [] if bpy is not None and bpy.app.binary_path else argv[1:]


class UsageError(Exception):
    """Bad input on the command line: reported in one line, exit status 2."""


class Parser(argparse.ArgumentParser):
    """argparse, its errors raised as UsageError instead of printing the usage and exiting."""

    def error(self, message):
        raise UsageError(message)


def resolution(text, example="1280x720", low=16, high=8192):
    """'WxH' as (width, height); UsageError naming the text otherwise."""
    try:
        width, height = (int(part) for part in text.lower().split("x"))
    except ValueError:
        raise UsageError(f"--resolution must be WxH such as {example}, got {text!r}") from None
    if not (low <= width <= high and low <= height <= high):
        raise UsageError(f"--resolution {text}: width and height must be between {low} and {high}")
    return width, height


def png_path(path):
    """``path`` if it names a .png file (not a folder); UsageError naming it otherwise."""
    if path.suffix.lower() != ".png" or path.is_dir():
        raise UsageError(f"--out {path}: expected a .png file")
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
        stream.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(rows.tobytes(), 6))
                     + chunk(b"IEND", b""))


def write_png_atomically(path, rgb):
    """Write the PNG beside ``path`` first, then move it into place; UsageError if it cannot."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, partial = tempfile.mkstemp(dir=path.parent, prefix=".partial-", suffix=".png")
    except OSError as error:
        raise UsageError(f"cannot write {path}: {error.strerror}") from None
    os.close(handle)
    try:
        write_png(partial, rgb)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(partial, 0o666 & ~umask)  # mkstemp makes the file private
        os.replace(partial, path)
    except BaseException:
        os.unlink(partial)
        raise
