"""What the safe writes need from the operating system, the same on Windows, macOS and Linux:
a file made new or an existing one opened, never through a link; a lock on an open file, held
until it is closed; a lock file removed only once nobody has it open; whether a process lives,
asked without a signal; two names swapped in one step where the system can; SIGINT and SIGTERM
held for a moment; the longest path the system takes.

On POSIX these are ``O_NOFOLLOW``, ``flock``, ``kill(pid, 0)``, ``renameat2`` (Linux) or
``renamex_np`` (macOS) and ``pthread_sigmask``. On Windows they are kernel32's ``CreateFileW``
with ``FILE_FLAG_OPEN_REPARSE_POINT`` (a symbolic link or a junction is a reparse point: opened
itself, and refused), ``LockFileEx``, ``OpenProcess`` and ``GetExitCodeProcess``, through
ctypes; Windows cannot swap two names, and a signal is held by deferring Python's own handler.
Each is chosen by what the system has, not by its name. Standard library only; imports nothing
of qd's, and never bpy.
"""

import contextlib
import ctypes
import errno
import functools
import os
import signal
import stat
import threading
from collections.abc import Iterable, Iterator

StrPath = str | os.PathLike[str]  # a path as the functions here take it
NOFOLLOW = getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_BINARY", 0)
NAME_SURROGATE = (
    0x20000000  # the bit of a reparse tag that makes it a link to another name (a symbolic link, a junction)
)
FILE_ATTRIBUTE_REPARSE_POINT = 0x400
WINDOWS_PATH_MAX = 259  # characters in a path (MAX_PATH, less its NUL) unless long paths are enabled
WINDOWS_LONG_PATH_MAX = 32_767
WINDOWS_FOLDER_MAX = WINDOWS_PATH_MAX - 12  # a folder's path leaves room for an 8.3 name in it


def _kernel32():
    """kernel32 with its last error kept (Windows), or None."""
    windll = getattr(ctypes, "WinDLL", None)
    return windll("kernel32", use_last_error=True) if windll is not None else None


KERNEL32 = _kernel32()
WINDOWS = KERNEL32 is not None


@functools.cache
def _libc():
    """The C library of this process (POSIX), or None where there is none to open (Windows)."""
    try:
        return ctypes.CDLL(None, use_errno=True)
    except (OSError, TypeError):  # Windows: CDLL takes no None
        return None


def _windows_error(path=None):
    code = ctypes.get_last_error()
    return OSError(0, ctypes.FormatError(code).strip(), None if path is None else str(path), code)


if not WINDOWS:
    import fcntl
else:
    import msvcrt
    from ctypes import wintypes

    class _Overlapped(ctypes.Structure):
        _fields_ = [
            ("internal", ctypes.c_void_p),
            ("internal_high", ctypes.c_void_p),
            ("offset", wintypes.DWORD),
            ("offset_high", wintypes.DWORD),
            ("event", wintypes.HANDLE),
        ]

    KERNEL32.CreateFileW.argtypes = [
        wintypes.LPCWSTR,
        wintypes.DWORD,
        wintypes.DWORD,
        ctypes.c_void_p,
        wintypes.DWORD,
        wintypes.DWORD,
        wintypes.HANDLE,
    ]
    KERNEL32.CreateFileW.restype = wintypes.HANDLE
    for _name in ("LockFileEx", "UnlockFileEx"):
        getattr(KERNEL32, _name).restype = wintypes.BOOL
    KERNEL32.LockFileEx.argtypes = [wintypes.HANDLE, wintypes.DWORD, wintypes.DWORD, wintypes.DWORD, wintypes.DWORD]
    KERNEL32.LockFileEx.argtypes += [ctypes.POINTER(_Overlapped)]
    KERNEL32.UnlockFileEx.argtypes = [wintypes.HANDLE, wintypes.DWORD, wintypes.DWORD, wintypes.DWORD]
    KERNEL32.UnlockFileEx.argtypes += [ctypes.POINTER(_Overlapped)]
    KERNEL32.OpenProcess.argtypes = [wintypes.DWORD, wintypes.BOOL, wintypes.DWORD]
    KERNEL32.OpenProcess.restype = wintypes.HANDLE
    KERNEL32.GetExitCodeProcess.argtypes = [wintypes.HANDLE, ctypes.POINTER(wintypes.DWORD)]
    KERNEL32.CloseHandle.argtypes = [wintypes.HANDLE]

    INVALID_HANDLE = wintypes.HANDLE(-1).value
    GENERIC_READ_WRITE = 0x80000000 | 0x40000000
    SHARE_READ_WRITE = 0x1 | 0x2  # not FILE_SHARE_DELETE: nobody removes or renames the file while it is open
    CREATE_NEW, OPEN_EXISTING = 1, 3
    FILE_FLAG_OPEN_REPARSE_POINT = 0x00200000
    DELETE, SHARE_ALL = 0x00010000, 0x1 | 0x2 | 0x4
    ERROR_ACCESS_DENIED, ERROR_SHARING_VIOLATION, ERROR_LOCK_VIOLATION = 5, 32, 33
    LOCKFILE_FAIL_IMMEDIATELY, LOCKFILE_EXCLUSIVE_LOCK = 0x1, 0x2
    PROCESS_QUERY_LIMITED_INFORMATION, STILL_ACTIVE = 0x1000, 259

    def _open(path, disposition):
        handle = KERNEL32.CreateFileW(
            str(path), GENERIC_READ_WRITE, SHARE_READ_WRITE, None, disposition, FILE_FLAG_OPEN_REPARSE_POINT, None
        )
        if handle in (None, INVALID_HANDLE):
            raise _windows_error(path)
        return msvcrt.open_osfhandle(handle, 0)

    def _lock_range(descriptor, flags):
        """LockFileEx on the first byte of the file (past its end: nothing is read or written there)."""
        overlapped = _Overlapped()
        if KERNEL32.LockFileEx(msvcrt.get_osfhandle(descriptor), flags, 0, 1, 0, ctypes.byref(overlapped)):
            return
        if ctypes.get_last_error() == ERROR_LOCK_VIOLATION:
            raise BlockingIOError("the file is locked by another process")
        raise _windows_error()

    def _unlock_range(descriptor):
        overlapped = _Overlapped()
        KERNEL32.UnlockFileEx(msvcrt.get_osfhandle(descriptor), 0, 1, 0, ctypes.byref(overlapped))


def open_new(path: StrPath) -> int:
    """A descriptor (read and write) of a new, empty file at ``path``, made by this call or
    FileExistsError: never through a link at the name (a dangling one included)."""
    if WINDOWS:
        return _open(path, CREATE_NEW)
    return os.open(path, os.O_RDWR | os.O_CREAT | os.O_EXCL | NOFOLLOW, 0o644)


def open_existing(path: StrPath) -> int:
    """A descriptor (read and write) of what is at ``path``, never followed through a link:
    OSError for a link on POSIX (ELOOP); on Windows the link itself is opened (``is_link_stat`` of
    its ``os.fstat`` says so). FileNotFoundError if nothing is there."""
    if WINDOWS:
        return _open(path, OPEN_EXISTING)
    return os.open(path, os.O_RDWR | NOFOLLOW | getattr(os, "O_NONBLOCK", 0))


def is_link_stat(found: os.stat_result) -> bool:
    """Whether the ``os.stat_result`` ``found`` (from lstat or fstat, or a folder entry's stat
    without following links) is a link: a symbolic link, or on Windows any reparse point that
    names another place (a junction, a mount point). Other reparse points (a file kept in the
    cloud) are files. An fstat of a reparse point opened itself has its attribute but no tag."""
    if stat.S_ISLNK(found.st_mode):
        return True
    if not getattr(found, "st_file_attributes", 0) & FILE_ATTRIBUTE_REPARSE_POINT:
        return False
    tag = getattr(found, "st_reparse_tag", 0)
    return tag == 0 or bool(tag & NAME_SURROGATE)


def is_link(path: StrPath) -> bool:
    """Whether ``path`` is a link (``is_link_stat``); False if nothing is there."""
    try:
        return is_link_stat(os.lstat(path))
    except FileNotFoundError:
        return False


def in_use(path: StrPath) -> bool:
    """Whether another program holds the file ``path`` open in a way that keeps it from being
    replaced or removed (Windows: opened without FILE_SHARE_DELETE, as most programs open a file
    they play or show); never on POSIX, which replaces and removes open files. False for a
    folder or nothing there."""
    if not WINDOWS:
        return False
    handle = KERNEL32.CreateFileW(str(path), DELETE, SHARE_ALL, None, OPEN_EXISTING, FILE_FLAG_OPEN_REPARSE_POINT, None)
    if handle in (None, INVALID_HANDLE):
        return ctypes.get_last_error() == ERROR_SHARING_VIOLATION  # type: ignore[attr-defined]  # Windows only (as typed)
    KERNEL32.CloseHandle(handle)
    return False


def lock(descriptor: int, shared: bool = False) -> None:
    """Lock the open file ``descriptor`` (shared: together with other shared holders) until it is
    closed or ``unlock``; BlockingIOError at once if another holder keeps it from us."""
    if WINDOWS:
        _lock_range(descriptor, LOCKFILE_FAIL_IMMEDIATELY | (0 if shared else LOCKFILE_EXCLUSIVE_LOCK))
        return
    fcntl.flock(descriptor, (fcntl.LOCK_SH if shared else fcntl.LOCK_EX) | fcntl.LOCK_NB)


def sole_holder(descriptor: int) -> bool:
    """Make this process's shared lock on ``descriptor`` exclusive if nobody else holds it: True;
    False if another holder does (the lock may then be given up: this is for letting go)."""
    if WINDOWS:
        _unlock_range(descriptor)  # Windows does not convert a lock: let go, then try alone
    try:
        lock(descriptor)
    except BlockingIOError:
        return False
    return True


def remove_held(descriptor: int, path: StrPath) -> None:
    """Remove the lock file ``path`` that this process holds through ``descriptor``, and close it.
    POSIX removes it first, so that nobody wins a lock on a file no longer at its name (a new
    holder checks that its file is still there). Windows removes no open file: it is closed
    first, and left if someone opened it meanwhile (a sharing violation: it is theirs now)."""
    if WINDOWS:
        os.close(descriptor)
        with contextlib.suppress(FileNotFoundError, PermissionError):
            os.unlink(path)
        return
    try:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(path)
    finally:
        os.close(descriptor)


def alive(pid: int) -> bool:
    """Whether the process ``pid`` is running (on this machine), asked without sending it anything."""
    if WINDOWS:
        handle = KERNEL32.OpenProcess(PROCESS_QUERY_LIMITED_INFORMATION, False, pid)
        if not handle:
            return ctypes.get_last_error() == ERROR_ACCESS_DENIED  # another user's live process  # type: ignore[attr-defined]  # Windows only (as typed)
        try:
            code = wintypes.DWORD()
            return bool(KERNEL32.GetExitCodeProcess(handle, ctypes.byref(code))) and code.value == STILL_ACTIVE
        finally:
            KERNEL32.CloseHandle(handle)
    try:
        os.kill(pid, 0)  # signal 0 only asks (on POSIX; on Windows it would be CTRL_C_EVENT)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    return True


def exchange(first: StrPath, second: StrPath) -> bool:
    """Swap the names ``first`` and ``second`` in one step: True; False where the system (or the
    file system) cannot: Windows, a Linux before renameat2, NFS. OSError for another failure."""
    libc = _libc()
    if libc is None:
        return False
    renameat2 = getattr(libc, "renameat2", None)  # Linux 3.15, glibc 2.28
    renamex_np = getattr(libc, "renamex_np", None)  # macOS 10.12
    if renameat2 is not None:
        at_working_folder, rename_exchange = -100, 2
        done = renameat2(at_working_folder, os.fsencode(first), at_working_folder, os.fsencode(second), rename_exchange)
    elif renamex_np is not None:
        rename_swap = 2
        done = renamex_np(os.fsencode(first), os.fsencode(second), rename_swap)
    else:
        return False
    if done == 0:
        return True
    number = ctypes.get_errno()
    if number in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
        return False
    raise OSError(number, os.strerror(number), str(second))


@contextlib.contextmanager
def signals_held(numbers: Iterable[int]) -> Iterator[None]:
    """The signals ``numbers`` wait until the block is done: blocked (POSIX), or on Windows, which
    has no signal mask, caught by a handler of this block's and given, after it, to the Python
    handler they would have reached (a handler set from C, which Python cannot put back, is left
    as it is; so is every handler outside the main thread, the only one Python's handlers run in)."""
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_BLOCK, numbers)
        try:
            yield
        finally:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, numbers)
        return
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []
    set_from_python = {number: signal.getsignal(number) for number in numbers}
    previous = {number: handler for number, handler in set_from_python.items() if callable(handler)}
    for number in previous:
        signal.signal(number, lambda number, _frame: caught.append(number))
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
        for number in caught:
            previous[number](number, None)


def path_limit(folder: StrPath | None = None) -> tuple[int, int]:
    """(the longest path of a file, of a folder) this system takes, counted as ``path_length``
    counts: on Windows 259 and 247 characters (MAX_PATH) unless long paths are enabled for this
    process (``RtlAreLongPathsEnabled``: the system's setting and the program's manifest); on
    POSIX the file system's PATH_MAX at ``folder``, less its NUL."""
    if WINDOWS:
        ntdll = ctypes.WinDLL("ntdll")  # type: ignore[attr-defined]  # Windows only (as typed)
        enabled = getattr(ntdll, "RtlAreLongPathsEnabled", None)
        if enabled is not None and enabled():
            return WINDOWS_LONG_PATH_MAX, WINDOWS_LONG_PATH_MAX
        return WINDOWS_PATH_MAX, WINDOWS_FOLDER_MAX
    try:
        longest = os.pathconf(folder or os.curdir, "PC_PATH_MAX") - 1
    except (OSError, ValueError):
        longest = 4095
    return longest, longest


def path_length(path: StrPath) -> int:
    """The length of ``path`` as the system counts it: UTF-16 code units on Windows, bytes elsewhere."""
    text = os.fspath(path)
    return len(text.encode("utf-16-le")) // 2 if WINDOWS else len(os.fsencode(text))
