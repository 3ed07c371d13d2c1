"""Outputs that never lie, without Blender: temporaries beside the final name, a lock per output,
PNGs and .blend files checked from their bytes, and a swap that replaces a file or a folder whole.

A temporary is named ``.qd-tmp.<host>.<pid>.<random><suffix>`` in the output's folder: unique per
run, short whatever the output's name, and marked with its owner (a digest of the host's name, for
folders that several machines share, and the process) so that a later run on the same machine
removes those of runs that died (``remove_dead_temporaries``). It is created by this run, exclusively
and without following a link (a name planted there, a symbolic link included, fails the run
rather than redirecting a write). A run claims each output with a lock on ``.qd-lock.<name>``
beside it for the whole run (held by the open file: ``system.lock``), made the same way or, left
by a run that died, opened without following a link; a second run is refused (``OutputInUse``),
and so is anything at the lock's name that is not a plain file of its own (``NotOurs``).
``check_in_the_way`` and ``check_folder`` refuse, before any work, what sits at an output's path
that a run does not write: folders, links (on Windows junctions too), other files, and on Windows
a file another program holds open (Windows replaces no open file). ``check_names`` refuses names
that Windows cannot hold or takes for something else, on every system. SIGINT and SIGTERM (and
Windows' Ctrl+Break) (``stop_on_signals``) remove this run's temporaries and locks and exit 128 +
the signal's number; renames into place hold those signals until they are done. A folder is
replaced by swapping two names in one step where the system can, else by renaming the previous
folder aside (``.qd-old.<name>``) and the new one into place, undone if the second rename fails
and finished by the next run to claim it if the process died between them.
"""

import contextlib
import errno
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
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from types import FrameType

from . import system

NAME_MAX = 255  # bytes in one file name (ext4, tmpfs, btrfs, xfs)
TEMPORARY = ".qd-tmp."
HOST = hashlib.sha256(socket.gethostname().encode()).hexdigest()[:8]
LOCK = ".qd-lock."
ASIDE = ".qd-old."  # a folder output's previous self, renamed aside while its successor is renamed in
LOCK_ATTEMPTS = 10  # a lock file removed under us is opened again, at most this often
PID_DIGITS = 10  # a 32-bit process id: Windows' (Linux's largest pid_max, 4194304, has 7 digits)
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
PNG_CHANNELS = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}  # colour type: samples a pixel
STOPPING = (signal.SIGINT, signal.SIGTERM, *filter(None, [getattr(signal, "SIGBREAK", None)]))  # Ctrl+Break

Handler = Callable[[int, FrameType | None], object] | int | None  # what signal.signal returns and takes back
_live: set[Path] = set()  # this run's temporaries, removed on failure or a signal
_held: dict[
    Path, tuple[int, bool]
] = {}  # the locks this run holds: {lock file: (descriptor, shared)}, removed by their last holder
_pending: list[tuple[Path, Path, Callable[[], None], list[Path]]] | None = (
    None  # inside ``together``: (temporary, final, rename, files) for each output waiting
)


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


def _longest_temporary_name(final):
    """A temporary's name for ``final`` at its longest (the longest process id)."""
    return f"{TEMPORARY}{HOST}.{'9' * PID_DIGITS}.{'0' * 8}{final.suffix}"


def temporary_name_length(final: Path) -> int:
    """The most bytes a temporary's name for ``final`` takes (the longest process id)."""
    return len(os.fsencode(_longest_temporary_name(final)))


def temporary(final: Path, folder: bool = False, within: Path | None = None) -> Path:
    """A fresh temporary beside ``final`` (or in ``within``), created now, exclusively and not
    through a link: an empty file, or with ``folder`` an empty folder; registered for removal."""
    path = _fresh_name(final, within)
    if folder:
        path.mkdir(mode=0o755)  # mkdir makes a new folder or fails, a link at the name included
    else:
        os.close(system.open_new(path))
    _live.add(path)
    return path


def discard(path: Path) -> None:
    """Remove a temporary (a file or a folder) if it exists, and forget it."""
    with contextlib.suppress(FileNotFoundError):
        if path.is_dir() and not system.is_link(path):
            shutil.rmtree(path)
        else:
            path.unlink()
    _live.discard(path)


@contextlib.contextmanager
def writing(final: Path, folder: bool = False, within: Path | None = None) -> Iterator[Path]:
    """A temporary beside ``final`` (see ``temporary``) for the block to write, check and
    ``replace``; any failure there becomes WriteFailed naming ``final`` and the cause (a full
    disk named as such, whoever reports it), and the temporary is removed (as it is after the
    block unless ``together`` holds it for renaming)."""
    try:
        partial = temporary(final, folder, within)
    except OSError as error:
        raise WriteFailed(f"{final}: {_cause(error)}") from None
    try:
        yield partial
    except Damaged as error:
        raise WriteFailed(f"{final}: {_full_disk(partial) or error}") from None
    except OSError as error:
        raise WriteFailed(f"{final}: {_cause(error)}") from None
    except RuntimeError as error:  # Blender's operators report a failed write this way
        raise WriteFailed(f"{final}: {_full_disk(partial) or ' '.join(str(error).split())}") from None
    finally:
        if not _handed_over(partial):
            discard(partial)


def _cause(error):
    """An OSError's cause in words: a full disk in the same words on every system (Windows says
    "There is not enough space on the disk")."""
    if error.errno == errno.ENOSPC:
        return os.strerror(errno.ENOSPC)
    return error.strerror or str(error)


FULL = 64 * 1024  # bytes free under which a failed writer is taken to have run out of space


def _full_disk(partial):
    """The cause 'No space left on device' if the file system ``partial`` is on has (nearly) no
    room left: a writer that reports only that it failed (Blender's movie writer blames the codec)."""
    try:
        usage = shutil.disk_usage(partial.parent)
    except OSError:
        return None
    return os.strerror(errno.ENOSPC) if usage.free < FULL else None


def _found(path):
    """What is at ``path`` (``os.lstat``: a link itself, not followed), None if nothing."""
    try:
        return os.lstat(path)
    except FileNotFoundError:
        return None


def _plain(found, test=stat.S_ISREG):
    """Whether ``found`` (a stat result) is a plain file (or with ``test``, a folder), not a link."""
    return test(found.st_mode) and not system.is_link_stat(found)


def check_in_the_way(final: Path) -> None:
    """NotOurs unless ``final`` is missing or a plain file (a previous output, replaced whole):
    a folder, a link, a device or a pipe there is not a run's to replace. OutputInUse for a file
    that another program holds open where that keeps it from being replaced (Windows)."""
    found = _found(final)
    if found is not None and not _plain(found):
        raise NotOurs(f"{final} is {_what(found)}, not a file this run writes: move it away or choose another path")
    if found is not None and system.in_use(final):
        raise OutputInUse(f"{final} is open in another program, and Windows replaces no open file: close it")


def check_folder(folder: Path, ours: Callable[[str], bool], whole: bool) -> None:
    """NotOurs unless the folder output ``folder`` is missing or a folder where every entry whose
    name ``ours`` matches (what the run writes) is a plain file and, for a ``whole`` run (which
    replaces the folder), there is nothing else but temporaries of runs."""
    there = _found(folder)
    if there is None:
        return
    if not _plain(there, stat.S_ISDIR):
        raise NotOurs(f"{folder} is {_what(there)}, not a folder: move it away or choose another path")
    with os.scandir(folder) as entries:
        found = {entry.name: entry.stat(follow_symlinks=False) for entry in entries}
    for name, entry in sorted(found.items()):
        if ours(name) and not _plain(entry):
            raise NotOurs(f"{folder / name} is {_what(entry)}, not a frame: move it away")
    others = sorted(name for name in found if not (ours(name) or name.startswith(TEMPORARY)))
    if whole and others:
        raise NotOurs(
            f"{folder}: a whole run replaces the folder, which holds {len(others)} other entries such as "
            f"{others[0]!r} ({_what(found[others[0]])}): give a new folder, one of frames, or --frames A:B"
        )


WINDOWS_DEVICES = {
    "CON",
    "PRN",
    "AUX",
    "NUL",
    *(f"{port}{n}" for port in ("COM", "LPT") for n in "0123456789\xb9\xb2\xb3"),
}
WINDOWS_FORBIDDEN = re.compile(r'[<>:"/\\|?*\x00-\x1f]')


def name_problem(name: str) -> str | None:
    """Why Windows cannot hold a file or folder named ``name``, or would take it for something
    else, in words; None for a name it holds as it is. Its forbidden characters (``<>:"/\\|?*``
    and the control characters: ``a:b`` would be a stream of the file ``a``), a dot or a space at
    the end (dropped: ``x.`` becomes ``x``), and a device's name with any extension and in any
    case (``CON``, ``nul.txt``, ``COM1.mp4``: the device, not a file). Pure: no file is looked at."""
    forbidden = WINDOWS_FORBIDDEN.search(name)
    if forbidden:
        return f"holds {forbidden.group()!r}, which Windows does not allow in a name"
    if name.endswith((".", " ")):
        return "ends in a dot or a space, which Windows drops from a name"
    device = name.split(".", 1)[0].rstrip(" ").upper()
    if device in WINDOWS_DEVICES:
        return f"is {device}, a device on Windows (with any extension), not a file"
    return None


def check_names(path: Path) -> None:
    """ValueError naming the first name that writing ``path`` would create (its own, and each
    folder on the way that is missing) which Windows cannot hold (``name_problem``), on every
    system: on Windows it would fail or become something else, and from elsewhere it could not be
    copied to Windows or to a USB stick's FAT file system. Folders that exist are the system's own."""
    names = [path.name]
    folder = path.parent
    while folder != folder.parent and not folder.exists():  # each pass moves up a folder
        names.append(folder.name)
        folder = folder.parent
    for name in reversed(names):
        problem = name_problem(name)
        if problem:
            raise ValueError(f"{path}: the name {name!r} {problem}: choose another")


def check_lengths(final: Path, folder: bool = False, within: Path | None = None, inner: int = 0) -> None:
    """ValueError unless the paths a run makes for the output ``final`` fit the system's limit
    (``system.path_limit``; on Windows MAX_PATH unless long paths are enabled): ``final`` itself,
    its lock, its temporary (made in ``within``, by default beside it), and for a ``folder``
    (holding names of ``inner`` characters) the names inside both and its name aside."""
    files: list[str | Path] = [lock_path(final)]
    folders: list[str | Path] = []
    temporary = os.path.join(within or final.parent, _longest_temporary_name(final))
    if folder:
        folders += [final, temporary, _beside(final, ASIDE)]
        files += [os.path.join(final, "x" * inner), os.path.join(temporary, "x" * inner)]
    else:
        files += [final, temporary]
    file_limit, folder_limit = system.path_limit(_existing(final.parent))
    for path, limit in [(path, file_limit) for path in files] + [(path, folder_limit) for path in folders]:
        length = system.path_length(os.path.abspath(path))
        if length > limit:
            raise ValueError(
                f"{final}: the run would make paths of {length} characters there, past the system's {limit}: "
                "choose a shorter path"
            )


def _existing(folder):
    """``folder``, or the nearest folder above it that exists."""
    while not folder.exists() and folder != folder.parent:  # each pass moves up a folder
        folder = folder.parent
    return folder


def _what(found):
    """What the stat result ``found`` is, in words."""
    if stat.S_ISLNK(found.st_mode):
        return "a symbolic link"
    if system.is_link_stat(found):
        return "a junction (a link)" if stat.S_ISDIR(found.st_mode) else "a link (a reparse point)"
    kinds = ((stat.S_ISDIR, "a folder"), (stat.S_ISREG, "a file"))
    return next((name for test, name in kinds if test(found.st_mode)), "a device, pipe or socket")


def discard_all() -> None:
    """Remove this run's temporaries and let go of its locks (removing their files)."""
    for path in list(_live):
        with contextlib.suppress(OSError):
            discard(path)
    for path in list(_held):
        with contextlib.suppress(OSError):  # a signal's handler must reach its exit
            _release(path)


def remove_dead_temporaries(folder: Path) -> None:
    """Remove the temporaries in ``folder`` made on this machine by a process that is gone, and lock
    files nobody holds."""
    with contextlib.suppress(FileNotFoundError), os.scandir(folder) as entries:
        for entry in entries:
            owner = re.fullmatch(re.escape(TEMPORARY) + r"([0-9a-f]{8})\.(\d+)\..*", entry.name, re.DOTALL)
            path = folder / entry.name
            if owner and owner.group(1) == HOST and not system.alive(int(owner.group(2))):
                with contextlib.suppress(OSError):
                    discard(path)
            elif entry.name.startswith(LOCK) and path not in _held and entry.is_file(follow_symlinks=False):
                with contextlib.suppress(OSError, OutputInUse, NotOurs), _locked(path):
                    pass  # held alone: nobody's, and removed on letting go


def _beside(final, prefix):
    """``prefix`` + ``final``'s name beside it, or a digest of the name where that would be too long."""
    name = prefix + final.name
    if len(name.encode()) > NAME_MAX:
        name = prefix + hashlib.sha256(final.name.encode()).hexdigest()
    return final.parent / name


def lock_path(final: Path) -> Path:
    """The lock file's path for ``final``: its name, or a digest of it where that would be too long."""
    return _beside(final, LOCK)


def _open_lock(path):
    """A descriptor of the lock file at ``path``: made exclusively, or the plain file a run that
    died left there, opened without following a link; None if it vanished meanwhile; NotOurs
    for anything else there."""
    try:
        return system.open_new(path)
    except FileExistsError:
        pass
    try:
        descriptor = system.open_existing(path)
    except FileNotFoundError:
        return None
    except OSError:
        found = _found(path)
        if found is None or _plain(found):
            raise
        raise NotOurs(f"{path} is {_what(found)}, not a lock of qd's: remove it") from None
    found = os.fstat(descriptor)
    if not _plain(found) or found.st_nlink != 1:
        os.close(descriptor)
        raise NotOurs(f"{path} is {_what(found)} with {found.st_nlink} names, not a lock of qd's: remove it")
    return descriptor


@contextlib.contextmanager
def _locked(path, shared=False):
    """Hold a lock on the file at ``path`` (created if missing); OutputInUse if another run holds it
    (with ``shared``, if another run holds it exclusively: shared holders coexist). Letting go
    removes the file, a shared holder's only if it is the last (``_release``).

    A lock won on a file that is no longer at ``path`` (its holder removed it on letting go) is
    worthless: open the path again."""
    for _ in range(LOCK_ATTEMPTS):
        descriptor = _open_lock(path)
        if descriptor is None:
            continue
        try:
            system.lock(descriptor, shared)
        except BlockingIOError:
            os.close(descriptor)
            raise OutputInUse(path) from None
        try:
            same = os.path.samestat(os.fstat(descriptor), os.stat(path))
        except FileNotFoundError:
            same = False
        if same:
            _held[path] = (descriptor, shared)
            try:
                yield
            finally:
                if path in _held:  # unless a signal's discard_all let go of it
                    _release(path)
            return
        os.close(descriptor)
    raise OutputInUse(path)


def _release(path):
    """Let go of the lock on ``path``, removing its file unless another run holds it too (shared)."""
    descriptor, shared = _held.pop(path)
    if shared and not system.sole_holder(descriptor):
        os.close(descriptor)
    else:
        system.remove_held(descriptor, path)


@contextlib.contextmanager
def claimed(final: Path, shared: bool = False) -> Iterator[None]:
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
            if not shared:
                _finish_swap(final)
            remove_dead_temporaries(final.parent)
            if final.is_dir() and not system.is_link(final):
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


def signals_held() -> contextlib.AbstractContextManager[None]:
    """SIGINT and SIGTERM wait until the block is done (renames are never left half-way)."""
    return system.signals_held(STOPPING)


def stop_on_signals(program: str) -> dict[int, Handler]:
    """SIGINT and SIGTERM (and Windows' Ctrl+Break): remove this run's temporaries and locks, say
    so, exit 128 + the signal.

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


def restore_signals(previous: dict[int, Handler]) -> None:
    """Put back the handlers ``stop_on_signals`` replaced (for callers in the same process). A
    handler that was not set from Python (None: Blender's own, in the binary) cannot be put back
    from Python; the default takes its place."""
    for number, handler in previous.items():
        signal.signal(number, signal.SIG_DFL if handler is None else handler)


def replace(new: Path, final: Path) -> None:
    """Rename the checked ``new`` (a file or a folder) over ``final``: now, or inside ``together``
    at its end. A folder is swapped in one step where the system can swap two names (it is then
    never missing), else through a name aside (``_swap_through_aside``); what ``final`` held is removed."""
    _commit(new, final, lambda: _rename_over(new, final), [final])


def replace_each(new: Path, names: Iterable[str], folder: Path) -> None:
    """Rename the checked files ``names`` from the temporary folder ``new`` (made in ``folder``
    where it exists: the same file system) into ``folder`` (made if missing), one by one,
    leaving its other files: now, or inside ``together`` at its end."""

    def rename():
        folder.mkdir(exist_ok=True)
        for name in names:
            os.replace(new / name, folder / name)
        discard(new)

    _commit(new, folder, rename, [folder / name for name in names])


@contextlib.contextmanager
def together() -> Iterator[None]:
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
        _rename_all(_pending)
    finally:
        for new, *_ in _pending:
            discard(new)
        _pending = None


def _commit(new, final, rename, files):
    """Rename ``new`` into place as ``final`` through ``rename`` (now, or at the end of
    ``together``); ``files`` are the files it replaces."""
    if _pending is None:
        _rename_all([(new, final, rename, files)])
    else:
        _pending.append((new, final, rename, files))


def _rename_all(pending):
    """Run the renames of ``pending`` ((temporary, final, rename, files replaced)) with the
    signals held, once no file they replace is held open by another program (Windows replaces
    no open file, and a refusal there would leave the outputs before it renamed and those
    after it not); WriteFailed naming the output otherwise."""
    for *_, files in pending:
        held_open = next((path for path in files if system.in_use(path)), None)
        if held_open is not None:
            raise WriteFailed(
                f"{held_open}: it is open in another program, and Windows replaces no open file: close it"
            )
    with signals_held():
        for _, final, rename, _ in pending:
            try:
                rename()
            except OSError as error:
                raise WriteFailed(f"{final}: {_cause(error)}") from None


def _handed_over(partial):
    return _pending is not None and any(new == partial for new, *_ in _pending)


def _rename_over(new, final):
    if final.is_dir() and not system.is_link(final):
        if system.exchange(new, final):
            discard(new)
        else:
            _swap_through_aside(new, final)
    else:
        os.replace(new, final)
        _live.discard(new)


def _swap_through_aside(new, final):
    """Replace the folder ``final`` by the folder ``new`` where the system cannot swap two names
    in one step (Windows): the previous folder renamed aside (``.qd-old.<name>``), the new one
    renamed into its place, then the previous removed. If the second rename fails the first is
    undone; if the process dies between them, the next claim of ``final`` puts the previous
    folder back (``_finish_swap``): a failure never leaves ``final`` missing for good."""
    _finish_swap(final)
    aside = _beside(final, ASIDE)
    os.rename(final, aside)
    try:
        os.rename(new, final)
    except BaseException:
        os.rename(aside, final)
        raise
    _live.discard(new)
    with contextlib.suppress(OSError):
        shutil.rmtree(aside)


def _finish_swap(final):
    """A folder swap that a process left half-way (``_swap_through_aside``) finished: the previous
    folder, aside, renamed back if ``final`` is missing, else removed (the new one is in place).
    Anything at the aside name that is not a plain folder is left alone."""
    aside = _beside(final, ASIDE)
    found = _found(aside)
    if found is None or not _plain(found, stat.S_ISDIR):
        return
    if _found(final) is None:
        os.rename(aside, final)
    else:
        with contextlib.suppress(OSError):
            shutil.rmtree(aside)


def check_png(path: Path, size: tuple[int, int] | None = None) -> None:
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
    if header is None:
        raise Damaged("the PNG has no IHDR chunk")
    width, height, depth, colour, _, _, interlace = header
    row = 1 + (width * PNG_CHANNELS.get(colour, 0) * depth + 7) // 8
    if interlace or not inflate.eof or inflated != height * row:
        raise Damaged(f"the PNG's image data holds {inflated} bytes, expected {height * row} for {width}x{height}")
    if size is not None and (width, height) != tuple(size):
        raise Damaged(f"the PNG is {width}x{height}, expected {size[0]}x{size[1]}")


ZSTD_FRAME = b"\x28\xb5\x2f\xfd"
ZSTD_SEEK_TABLE_FOOTER = 0x8F92EAB1  # zstd's seekable format, as Blender writes a compressed .blend
ZSTD_SKIPPABLE = 0x184D2A5E


def check_blend_structure(path: Path) -> None:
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
