"""Outputs that never lie, without Blender: temporaries beside the final name, a lock per output,
PNGs and .blend files checked from their bytes, and a swap that replaces a file or a folder whole.

A temporary is named ``.qd-tmp.<host>.<pid>.<random><suffix>`` in the output's folder: unique per
run, short whatever the output's name, and marked with its owner (a digest of the host's name, for
folders that several machines share, and the process) so that a later run on the same machine
removes those of runs that died (``remove_dead_temporaries``). It is created by this run, exclusively
and without following a link (a name planted there, a symbolic link included, fails the run
rather than redirecting a write). A run claims each output with ``flock`` on ``.qd-lock.<name>``
beside it for the whole run, made the same way or, left by a run that died, opened without following a
link; a second run is refused (``OutputInUse``), and so is anything at the lock's name that is not
a plain file of its own (``NotOurs``). ``check_in_the_way`` and ``check_folder`` refuse, before
any work, what sits at an output's path that a run does not write: folders, links, other files.
SIGINT and SIGTERM (``stop_on_signals``) remove this run's temporaries and locks and exit 128 +
the signal's number; renames into place hold those signals until they are done.
"""

import contextlib
import ctypes
import errno
import fcntl
import hashlib
import os
import re
import secrets
import shutil
import signal
import socket
import stat
import struct
import sys
import zlib

NAME_MAX = 255  # bytes in one file name (ext4, tmpfs, btrfs, xfs)
TEMPORARY = ".qd-tmp."
HOST = hashlib.sha256(socket.gethostname().encode()).hexdigest()[:8]
LOCK = ".qd-lock."
LOCK_ATTEMPTS = 10  # a lock file removed under us is opened again, at most this often
PID_DIGITS = 7  # Linux's largest pid_max, 4194304
EXCLUSIVE = os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
PNG_CHANNELS = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}  # colour type: samples a pixel
STOPPING = (signal.SIGINT, signal.SIGTERM)

_live = set()  # this run's temporaries and lock files, removed on failure or a signal
_shared = {}  # the shared locks this run holds: {lock file: descriptor}, removed by their last holder
_pending = None  # inside ``together``: (temporary, rename) for each output waiting to be renamed


class OutputInUse(Exception):
    """Another live run holds the output's lock (exit status 2)."""


class WriteFailed(Exception):
    """An output could not be written or failed its check; the message names the path and the cause."""


class Damaged(Exception):
    """A written file failed its check; the message is the cause."""


class NotOurs(Exception):
    """Something a run did not write is where it would write (exit status 2); nothing was touched."""


def _fresh_name(final, within=None):
    return (within or final.parent) / f"{TEMPORARY}{HOST}.{os.getpid()}.{secrets.token_hex(4)}{final.suffix}"


def temporary_name_length(final):
    """The most bytes a temporary's name for ``final`` takes (the longest process id)."""
    return len(f"{TEMPORARY}{HOST}.{'9' * PID_DIGITS}.{'0' * 8}".encode()) + len(os.fsencode(final.suffix))


def temporary(final, folder=False, within=None):
    """A fresh temporary beside ``final`` (or in ``within``), created now, exclusively and not
    through a link: an empty file, or with ``folder`` an empty folder; registered for removal."""
    path = _fresh_name(final, within)
    if folder:
        path.mkdir(mode=0o755)  # mkdir makes a new folder or fails, a link at the name included
    else:
        os.close(os.open(path, os.O_WRONLY | EXCLUSIVE, 0o644))
    _live.add(path)
    return path


def discard(path):
    """Remove a temporary (a file or a folder) if it exists, and forget it."""
    with contextlib.suppress(FileNotFoundError):
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        else:
            path.unlink()
    _live.discard(path)


@contextlib.contextmanager
def writing(final, folder=False, within=None):
    """A temporary beside ``final`` (see ``temporary``) for the block to write, check and
    ``replace``; any failure there becomes WriteFailed naming ``final`` and the cause (a full
    disk named as such, whoever reports it), and the temporary is removed (as it is after the
    block unless ``together`` holds it for renaming)."""
    try:
        partial = temporary(final, folder, within)
    except OSError as error:
        raise WriteFailed(f"{final}: {error.strerror or error}") from None
    try:
        yield partial
    except Damaged as error:
        raise WriteFailed(f"{final}: {_full_disk(partial) or error}") from None
    except OSError as error:
        raise WriteFailed(f"{final}: {error.strerror or error}") from None
    except RuntimeError as error:  # Blender's operators report a failed write this way
        raise WriteFailed(f"{final}: {_full_disk(partial) or ' '.join(str(error).split())}") from None
    finally:
        if not _handed_over(partial):
            discard(partial)


FULL = 64 * 1024  # bytes free under which a failed writer is taken to have run out of space


def _full_disk(partial):
    """The cause 'No space left on device' if the file system ``partial`` is on has (nearly) no
    room left: a writer that reports only that it failed (Blender's movie writer blames the codec)."""
    try:
        usage = shutil.disk_usage(partial.parent)
    except OSError:
        return None
    return os.strerror(errno.ENOSPC) if usage.free < FULL else None


def _mode(path):
    """The file type and mode of what is at ``path`` (a link itself, not followed), None if nothing."""
    try:
        return os.lstat(path).st_mode
    except FileNotFoundError:
        return None


def check_in_the_way(final):
    """NotOurs unless ``final`` is missing or a plain file (a previous output, replaced whole):
    a folder, a link, a device or a pipe there is not a run's to replace."""
    mode = _mode(final)
    if mode is not None and not stat.S_ISREG(mode):
        raise NotOurs(f"{final} is {_what(mode)}, not a file this run writes: move it away or choose another path")


def check_folder(folder, ours, whole):
    """NotOurs unless the folder output ``folder`` is missing or a folder where every entry whose
    name ``ours`` matches (what the run writes) is a plain file and, for a ``whole`` run (which
    replaces the folder), there is nothing else but temporaries of runs."""
    mode = _mode(folder)
    if mode is None:
        return
    if not stat.S_ISDIR(mode):
        raise NotOurs(f"{folder} is {_what(mode)}, not a folder: move it away or choose another path")
    with os.scandir(folder) as entries:
        found = {entry.name: entry.stat(follow_symlinks=False).st_mode for entry in entries}
    for name, mode in sorted(found.items()):
        if ours(name) and not stat.S_ISREG(mode):
            raise NotOurs(f"{folder / name} is {_what(mode)}, not a frame: move it away")
    others = sorted(name for name in found if not (ours(name) or name.startswith(TEMPORARY)))
    if whole and others:
        raise NotOurs(
            f"{folder}: a whole run replaces the folder, which holds {len(others)} other entries such as "
            f"{others[0]!r} ({_what(found[others[0]])}): give a new folder, one of frames, or --frames A:B"
        )


def _what(mode):
    kinds = ((stat.S_ISLNK, "a symbolic link"), (stat.S_ISDIR, "a folder"), (stat.S_ISREG, "a file"))
    return next((name for test, name in kinds if test(mode)), "a device, pipe or socket")


def discard_all():
    for path in list(_live):
        with contextlib.suppress(OSError):
            discard(path)
    for path, descriptor in list(_shared.items()):
        _remove_if_last(descriptor, path)


def _owner_is_alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    return True


def remove_dead_temporaries(folder):
    """Remove the temporaries in ``folder`` made on this machine by a process that is gone, and lock
    files nobody holds."""
    with contextlib.suppress(FileNotFoundError), os.scandir(folder) as entries:
        for entry in entries:
            owner = re.fullmatch(re.escape(TEMPORARY) + r"([0-9a-f]{8})\.(\d+)\..*", entry.name, re.DOTALL)
            path = folder / entry.name
            if owner and owner.group(1) == HOST and not _owner_is_alive(int(owner.group(2))):
                with contextlib.suppress(OSError):
                    discard(path)
            elif entry.name.startswith(LOCK) and path not in _live and entry.is_file(follow_symlinks=False):
                with contextlib.suppress(OSError, OutputInUse, NotOurs), _locked(path):
                    path.unlink()


def lock_path(final):
    """The lock file's path for ``final``: its name, or a digest of it where that would be too long."""
    name = LOCK + final.name
    if len(name.encode()) > NAME_MAX:
        name = LOCK + hashlib.sha256(final.name.encode()).hexdigest()
    return final.parent / name


def _open_lock(path):
    """A descriptor of the lock file at ``path``: made exclusively, or the plain file a run that
    died left there, opened without following a link; None if it vanished meanwhile; NotOurs
    for anything else there."""
    try:
        return os.open(path, os.O_RDWR | EXCLUSIVE, 0o644)
    except FileExistsError:
        pass
    try:
        descriptor = os.open(path, os.O_RDWR | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC)
    except FileNotFoundError:
        return None
    except OSError as error:
        what = {errno.ELOOP: "a symbolic link", errno.EISDIR: "a folder"}.get(error.errno)
        if what is None:
            raise
        raise NotOurs(f"{path} is {what}, not a lock of qd's: remove it") from None
    found = os.fstat(descriptor)
    if not stat.S_ISREG(found.st_mode) or found.st_nlink != 1:
        os.close(descriptor)
        raise NotOurs(f"{path} is {_what(found.st_mode)} with {found.st_nlink} names, not a lock of qd's: remove it")
    return descriptor


@contextlib.contextmanager
def _locked(path, shared=False):
    """Hold ``flock`` on the file at ``path`` (created if missing); OutputInUse if another run holds it
    (with ``shared``, if another run holds it exclusively: shared holders coexist).

    A holder removes its lock file before letting go, so a lock won on a file that is no longer at
    ``path`` is worthless: open the path again. A shared holder removes it only if it is the last."""
    for _ in range(LOCK_ATTEMPTS):
        descriptor = _open_lock(path)
        if descriptor is None:
            continue
        try:
            fcntl.flock(descriptor, (fcntl.LOCK_SH if shared else fcntl.LOCK_EX) | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(descriptor)
            raise OutputInUse(path) from None
        try:
            same = os.path.samestat(os.fstat(descriptor), os.stat(path))
        except FileNotFoundError:
            same = False
        if same:
            if shared:
                _shared[path] = descriptor
            try:
                yield
            finally:
                if shared:
                    _remove_if_last(descriptor, path)
                    del _shared[path]
                os.close(descriptor)
            return
        os.close(descriptor)
    raise OutputInUse(path)


def _remove_if_last(descriptor, path):
    """Remove a shared lock's file if no other run holds it: only once the lock is held exclusively."""
    try:
        fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return
    with contextlib.suppress(FileNotFoundError):
        os.unlink(path)


@contextlib.contextmanager
def claimed(final, shared=False):
    """Hold ``final``'s lock for the block (its folder created if missing, and removed again if
    left empty, as is a folder something re-created in its place during the block); the dead
    runs' temporaries beside it, and in it if it is a folder, are removed first. OutputInUse
    naming ``final`` if another run holds it. ``shared``: held together with other shared claims
    (chunks of one folder of frames, each replacing only its own files), refused only by a whole
    claim."""
    created = [folder for folder in [final.parent, *final.parent.parents] if not folder.exists()]
    final.parent.mkdir(parents=True, exist_ok=True)
    parent = os.stat(final.parent)
    path = lock_path(final)
    try:
        with contextlib.ExitStack() as held:
            try:
                held.enter_context(_locked(path, shared))
            except OutputInUse:  # only this lock's: one raised in the block names its own output
                raise OutputInUse(f"{final} is in use by another run (it holds {path.name})") from None
            if not shared:  # a shared lock is never removed on a signal, only by its last holder
                _live.add(path)
                held.callback(discard, path)
            remove_dead_temporaries(final.parent)
            if final.is_dir() and not final.is_symlink():
                remove_dead_temporaries(final)
            yield
    finally:
        _remove_if_recreated(final.parent, parent)
        for folder in created:
            with contextlib.suppress(OSError):
                folder.rmdir()


def _remove_if_recreated(folder, before):
    """Remove ``folder`` if it is empty and not the folder that was there (``before``, its stat):
    one a writer made again after it was removed."""
    with contextlib.suppress(OSError):
        if not os.path.samestat(os.stat(folder), before):
            folder.rmdir()


@contextlib.contextmanager
def signals_held():
    """SIGINT and SIGTERM wait until the block is done (renames are never left half-way)."""
    signal.pthread_sigmask(signal.SIG_BLOCK, STOPPING)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, STOPPING)


def stop_on_signals(program):
    """SIGINT and SIGTERM: remove this run's temporaries and locks, say so, exit 128 + the signal.

    Leaving with ``os._exit`` from the handler itself works even where the signal arrives inside
    Blender, which swallows exceptions raised in its callbacks; the handler runs at the next
    Python callback (every frame of a render). Returns the handlers it replaced."""

    def stop(number, _frame):
        discard_all()
        said = f"{program}: stopped by {signal.Signals(number).name}; previous outputs are unchanged"
        with contextlib.suppress(RuntimeError, OSError, ValueError):  # a stream the signal caught mid-write
            print(said, file=sys.stderr, flush=True)
        with contextlib.suppress(RuntimeError, OSError, ValueError):
            sys.stdout.flush()
        os._exit(128 + number)

    return {number: signal.signal(number, stop) for number in STOPPING}


def restore_signals(previous):
    """Put back the handlers ``stop_on_signals`` replaced (for callers in the same process). A
    handler that was not set from Python (None: Blender's own, in the binary) cannot be put back
    from Python; the default takes its place."""
    for number, handler in previous.items():
        signal.signal(number, signal.SIG_DFL if handler is None else handler)


def replace(new, final):
    """Rename the checked ``new`` (a file or a folder) over ``final``: now, or inside ``together``
    at its end. A folder is swapped in one step where the system can swap two names (it is then
    never missing), and what ``final`` held is removed."""
    _commit(new, lambda: _rename_over(new, final))


def replace_each(new, names, folder):
    """Rename the checked files ``names`` from the temporary folder ``new`` (made in ``folder``
    where it exists: the same file system) into ``folder`` (made if missing), one by one,
    leaving its other files: now, or inside ``together`` at its end."""

    def rename():
        folder.mkdir(exist_ok=True)
        for name in names:
            os.replace(new / name, folder / name)
        discard(new)

    _commit(new, rename)


@contextlib.contextmanager
def together():
    """Outputs replaced in the block are renamed into place at its end, all of them, and only if
    the whole block succeeded: a failed output never leaves the run's other outputs half-new.
    Inside another ``together`` block, the outer one renames them."""
    global _pending
    if _pending is not None:
        yield
        return
    _pending = []
    try:
        yield
        with signals_held():
            for _, rename in _pending:
                rename()
    finally:
        for new, _ in _pending:
            discard(new)
        _pending = None


def _commit(new, rename):
    if _pending is None:
        with signals_held():
            rename()
    else:
        _pending.append((new, rename))


def _handed_over(partial):
    return _pending is not None and any(new == partial for new, _ in _pending)


def _rename_over(new, final):
    if final.is_dir() and not final.is_symlink():
        if not _exchange(new, final):
            aside = _fresh_name(final)
            _live.add(aside)
            os.rename(final, aside)
            os.rename(new, final)
            new = aside
        discard(new)
    else:
        os.replace(new, final)
        _live.discard(new)


def _exchange(first, second):
    """Swap two names atomically (Linux renameat2 RENAME_EXCHANGE); False where unsupported."""
    renameat2 = getattr(ctypes.CDLL(None, use_errno=True), "renameat2", None)
    if renameat2 is None:
        return False
    at_working_folder, rename_exchange = -100, 2
    if renameat2(at_working_folder, os.fsencode(first), at_working_folder, os.fsencode(second), rename_exchange) == 0:
        return True
    number = ctypes.get_errno()
    if number in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
        return False
    raise OSError(number, os.strerror(number), str(second))


def check_png(path, size=None):
    """Damaged unless ``path`` is a whole PNG: every chunk's checksum, IHDR first, the image
    data inflating to exactly its rows, IEND at the end, and (width, height) == ``size`` if given."""
    data = path.read_bytes()
    if not data.startswith(PNG_SIGNATURE):
        raise Damaged(f"not a PNG ({len(data)} bytes)")
    at, header, inflate, inflated = len(PNG_SIGNATURE), None, zlib.decompressobj(), 0
    while True:  # each pass moves past one chunk, within the file's length
        if at + 12 > len(data):
            raise Damaged(f"the PNG ends before its IEND chunk (truncated at byte {len(data)})")
        length, kind = struct.unpack(">I4s", data[at : at + 8])
        if at + 12 + length > len(data):
            raise Damaged(f"the PNG ends inside its {kind.decode('latin-1')} chunk (truncated)")
        body, (crc,) = data[at + 8 : at + 8 + length], struct.unpack(">I", data[at + 8 + length : at + 12 + length])
        if zlib.crc32(kind + body) != crc:
            raise Damaged(f"the PNG's {kind.decode('latin-1')} chunk at byte {at} is damaged")
        if header is None and kind != b"IHDR":
            raise Damaged("the PNG does not start with IHDR")
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            try:
                inflated += len(inflate.decompress(body))
            except zlib.error as error:
                raise Damaged(f"the PNG's image data does not inflate: {error}") from None
        elif kind == b"IEND":
            break
        at += 12 + length
    width, height, depth, colour, _, _, interlace = header
    row = 1 + (width * PNG_CHANNELS.get(colour, 0) * depth + 7) // 8
    if interlace or not inflate.eof or inflated != height * row:
        raise Damaged(f"the PNG's image data holds {inflated} bytes, expected {height * row} for {width}x{height}")
    if size is not None and (width, height) != tuple(size):
        raise Damaged(f"the PNG is {width}x{height}, expected {size[0]}x{size[1]}")


ZSTD_FRAME = b"\x28\xb5\x2f\xfd"
ZSTD_SEEK_TABLE_FOOTER = 0x8F92EAB1  # zstd's seekable format, as Blender writes a compressed .blend
ZSTD_SKIPPABLE = 0x184D2A5E


def check_blend_structure(path):
    """Damaged unless ``path`` is a whole .blend: uncompressed, it starts with BLENDER and ends
    with the ENDB block's header; zstd-compressed, its seek table (the last frame) accounts for every byte.
    Blender's own reader accepts a file missing its tail, so this is checked from the bytes."""
    data = path.read_bytes()
    if data.startswith(b"BLENDER"):
        if data[-_block_header_size(data) :].startswith(b"ENDB"):
            return
        raise Damaged("the .blend does not end with its ENDB block (truncated)")
    if not data.startswith(ZSTD_FRAME) or len(data) < 17:
        raise Damaged(f"not a .blend ({len(data)} bytes)")
    frames, descriptor, magic = struct.unpack("<IBI", data[-9:])
    entry = 12 if descriptor & 0x80 else 8
    table = 8 + frames * entry + 9
    if (
        magic != ZSTD_SEEK_TABLE_FOOTER
        or table > len(data)
        or struct.unpack("<I", data[-table : -table + 4])[0] != ZSTD_SKIPPABLE
    ):
        raise Damaged("the compressed .blend has no seek table at its end (truncated)")
    sizes = struct.unpack(f"<{frames * entry // 4}I", data[-table + 8 : -9])[:: entry // 4]
    if sum(sizes) + table != len(data):
        raise Damaged(f"the compressed .blend's frames add up to {sum(sizes) + table} bytes, the file has {len(data)}")


def _block_header_size(data):
    """Bytes in a .blend's block header: 'BLENDER17-01v0500' (a header size, then format 01: 32
    bytes), or 'BLENDER-v402' ('-' 8-byte pointers, '_' 4-byte: 16 bytes and a pointer)."""
    if data[7:9].isdigit():
        return 32
    return 16 + (8 if data[7:8] == b"-" else 4)
