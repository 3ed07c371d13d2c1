"""What the command reads: a narration, a recording, a join plan. Each is a regular file (a
pipe, a device or a folder is refused before it is opened for reading, so nothing waits on
it), its size bounded before it is read, and never one of the run's own outputs (the same
file by any name, or a file inside a folder the run writes). Paths are text Blender can hold
(UTF-8). Every problem is a UsageError naming the option and the path. No bpy here."""

import os
import stat

from .cli import UsageError

NONBLOCKING = getattr(os, "O_NONBLOCK", 0)  # a FIFO opened for reading waits for a writer without it (POSIX)
BINARY = getattr(os, "O_BINARY", 0)  # Windows: no newline translation
READ_CHUNK = 1 << 20


def check_text_path(option, path):
    """UsageError unless ``path``, made absolute as Blender is given it, is text Blender's paths
    can hold: a name with a byte that is not UTF-8 (held by Python as a lone surrogate), here or
    in the working folder, is refused, the byte named."""
    text = os.fspath(path)
    try:
        os.path.abspath(text).encode("utf-8")
    except UnicodeEncodeError as error:
        absolute = os.path.abspath(text)
        byte = os.fsencode(absolute[error.start : error.start + 1])
        raise UsageError(
            f"{option} {os.fsencode(text)!r}: the path holds the byte {byte!r}, which is not UTF-8 text; "
            "Blender's paths are: rename it"
        ) from None


def _opened(named, path, limit):
    """A descriptor of the regular file ``path`` (opened without waiting on a pipe) and its size;
    UsageError, the file ``named`` as given, for anything else there, or a size past ``limit`` bytes."""
    try:
        descriptor = os.open(path, os.O_RDONLY | NONBLOCKING | BINARY)
    except OSError as error:
        raise UsageError(f"{named}: cannot read it ({error.strerror or error})") from None
    try:
        found = os.fstat(descriptor)
        if not stat.S_ISREG(found.st_mode):
            kind = "a folder" if stat.S_ISDIR(found.st_mode) else "a pipe, device or socket"
            raise UsageError(f"{named}: it is {kind}, not a file")
        if found.st_size > limit:
            raise UsageError(f"{named}: it has {found.st_size} bytes, more than the {limit} allowed")
    except BaseException:
        os.close(descriptor)
        raise
    return descriptor, found.st_size


def check_file(named, path, limit):
    """UsageError unless ``path`` is a regular file of at most ``limit`` bytes (see ``_opened``)."""
    descriptor, _ = _opened(named, path, limit)
    os.close(descriptor)


def read_bytes(named, path, limit):
    """The bytes of the regular file ``path``, at most ``limit`` of them, read in bounded steps
    (a file that grows past ``limit`` while it is read is refused); UsageError otherwise."""
    descriptor, _ = _opened(named, path, limit)
    try:
        parts, size = [], 0
        while size <= limit:  # each pass reads at least a byte, or ends
            part = os.read(descriptor, min(READ_CHUNK, limit + 1 - size))
            if not part:
                break
            parts.append(part)
            size += len(part)
    except OSError as error:
        raise UsageError(f"{named}: cannot read it ({error.strerror or error})") from None
    finally:
        os.close(descriptor)
    if size > limit:
        raise UsageError(f"{named}: it has more than the {limit} bytes allowed")
    return b"".join(parts)


def read_text(named, path, limit):
    """The UTF-8 text of the regular file ``path`` (see ``read_bytes``); UsageError naming the
    first byte that is not UTF-8."""
    data = read_bytes(named, path, limit)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise UsageError(f"{named}: byte {error.start + 1} is not UTF-8 text") from None


def _same_file(a, b):
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


def inside(path, folder):
    """Whether ``path`` is ``folder`` or lies within it, links followed."""
    real, within = os.path.realpath(path), os.path.realpath(folder)
    try:
        return os.path.commonpath([real, within]) == within
    except ValueError:  # Windows: on another drive
        return False


def check_not_an_output(option, path, files, folders):
    """UsageError if the input ``path`` is one of the run's output ``files`` (the same file
    through any link, spelling or case) or lies inside one of the output ``folders`` (replaced
    or written into by the run): the run would destroy what it reads."""
    for output in files:
        if _same_file(path, output):
            raise UsageError(
                f"{option} {path} is also an output of this run ({output}): it would be replaced; "
                "give the output another name, or move the input"
            )
    for folder in folders:
        if inside(path, folder):
            raise UsageError(
                f"{option} {path} lies inside {folder}, which this run writes: move it out, or write elsewhere"
            )
