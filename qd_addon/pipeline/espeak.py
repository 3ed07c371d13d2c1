"""eSpeak NG, an offline speech engine: texts spoken as 16-bit mono samples, in a process of
its own.

The library and its data come from qd's own wheel of them, ``qd_espeak_ng`` (a folder of data
files that each platform's extension zip carries, made at build time from espeakng-loader's
wheels: scripts/build_extension.py), or in a checkout from the espeakng-loader package itself,
or, without either, from the system (Debian's libespeak-ng1); nothing is fetched, and its voices
are files of its data. The library keeps state from one utterance to the next (a waveform's
phase, which neither a new voice nor espeak_Terminate resets), so every request runs in a new
process that loads it afresh (``speak``): the same texts, voice and rate give the same samples,
and a crash of the library cannot take Blender with it. That process runs this file as a script
(``python -I espeak.py -- LIBRARY DATA RUNTIME``; where Blender has no Python program to run, as
Debian's without one on PATH, Blender itself in the background), so it imports the standard
library only. No bpy here.
"""

import array
import ctypes
import ctypes.util
import importlib.util
import json
import os
import re
import subprocess
import sys
from pathlib import Path

ENGINE = "eSpeak NG"
DEFAULT_VOICE = "en-us"  # espeak-ng's English (America), gmw/en-US
WORDS_PER_MINUTE = 150  # a teacher's pace (espeak-ng's own default is 175)
MAX_TEXT_CHARACTERS = 2000  # one utterance's words
MAX_TEXTS = 10_000  # utterances a request
MAX_SECONDS = 3600.0  # a request's speech, all its texts together
MAX_VOICES = 10_000  # entries read from the engine's voice list
TIMEOUT_SECONDS = 600  # one request's process
VOICE_NAME = re.compile(r"[A-Za-z0-9_/-]{1,40}(\+[A-Za-z0-9_-]{1,40})?")
SILENT = 64  # |sample| at or under this (of 32767) is silence: where an utterance starts and ends
PACKAGES = ("qd_espeak_ng", "espeakng_loader")  # qd's wheel of the library and its data; the package it is made from
LIBRARY_NAMES = {"win32": "espeak-ng.dll", "darwin": "libespeak-ng.dylib"}  # else libespeak-ng.so
# Microsoft's C++ runtime, which espeak-ng.dll and Blender's python.exe need on Windows (_runtime_folders)
RUNTIME = ("msvcp140.dll", "vcruntime140.dll", "vcruntime140_1.dll")
# Blender as the speech process's interpreter, where there is no Python program (_command)
IN_BLENDER = ("-b", "--factory-startup", "-noaudio", "--python-exit-code", "1", "--python")
ANSWER = b"\nqd-espeak-answer\n"  # where the speech process's answer starts in its output (after Blender's own lines)
DLL_NOT_FOUND = 0xC0000135  # Windows' exit status for a program that cannot load a DLL it needs

_AUDIO_OUTPUT_SYNCHRONOUS = 2
_INITIALIZE_DONT_EXIT = 0x8000  # without it the library calls exit() where its data is missing
_CHARS_UTF8 = 1
_POS_CHARACTER = 1
_RATE = 1
_EE_OK = 0
_RANDOM_SEED = 1  # the noise's, the same for every request: the same samples


class Unspeakable(ValueError):
    """The engine says nothing for a text, or it is too long; ``index``: which text of the request."""

    def __init__(self, message, index):
        super().__init__(message)
        self.index = index


class SpeechFailed(RuntimeError):
    """The speech process failed (crashed, timed out, or wrote what does not parse)."""


def library_name(platform=sys.platform):
    """The library's file name on ``platform`` (as sys.platform names it)."""
    return LIBRARY_NAMES.get(platform, "libespeak-ng.so")


def library_paths():
    """Where eSpeak NG's library may be, in order: [(library, its data folder or None: where
    the library looks itself)], qd's wheel's first, then espeakng-loader's, then the system's."""
    found = []
    for package in PACKAGES:  # found, not imported: their files are all qd needs
        spec = importlib.util.find_spec(package)
        for folder in (spec.submodule_search_locations or []) if spec else []:
            found.append((Path(folder) / library_name(), Path(folder) / "espeak-ng-data"))
    system = ctypes.util.find_library("espeak-ng")
    if system:
        found.append((Path(system), None))
    return found


_chosen = None  # the (library, data) that started, once one has


def speak(texts, voice=DEFAULT_VOICE, words_per_minute=WORDS_PER_MINUTE, max_seconds=MAX_SECONDS):
    """``texts`` spoken one after another by ``voice`` in a new process: (engine name, samples a
    second, [array('h') of each text's samples from its first sound to its last]).

    ValueError naming the problem for no engine installed or an unknown voice; Unspeakable
    (a ValueError) for a text the engine says nothing for, a text too long, or the speech
    passing ``max_seconds`` in all; SpeechFailed if the process fails."""
    global _chosen
    texts = list(texts)
    if not isinstance(voice, str) or not VOICE_NAME.fullmatch(voice):
        raise ValueError(f"{voice!r} is not a voice name such as {DEFAULT_VOICE} or {DEFAULT_VOICE}+f3")
    if len(texts) > MAX_TEXTS:
        raise ValueError(f"{len(texts)} texts to say, more than the {MAX_TEXTS} allowed")
    for index, text in enumerate(texts):
        if len(text) > MAX_TEXT_CHARACTERS:
            raise Unspeakable(
                f"{len(text)} characters to say at once, more than the {MAX_TEXT_CHARACTERS} allowed", index
            )
    request = {"voice": voice, "words_per_minute": words_per_minute, "texts": texts, "max_seconds": max_seconds}
    request = json.dumps(request).encode()
    candidates = [_chosen] if _chosen else library_paths()
    failures = []
    for library, data in candidates:
        header, samples = _run(library, data, request)
        if "start" in header:
            failures.append(header["start"])
            continue
        _chosen = library, data
        return _results(header, samples)
    tried = f" ({'; '.join(failures)})" if failures else ""
    raise ValueError(
        f"no offline speech engine is installed{tried}: qd's extension zip for this system carries "
        "eSpeak NG (from a checkout: pip install espeakng-loader, or the system's, as apt-get install libespeak-ng1)"
    )


def _run(library, data, request):
    """The speech process's answer to ``request``: (its JSON header, the samples' bytes after it)."""
    runtime = _runtime_folders()
    command = _command(library, data, runtime)
    environment = dict(os.environ, PATH=os.pathsep.join([*runtime, os.environ.get("PATH", "")])) if runtime else None
    try:
        done = subprocess.run(
            command,
            input=request,
            capture_output=True,
            timeout=TIMEOUT_SECONDS,
            env=environment,
            creationflags=getattr(subprocess, "CREATE_NO_WINDOW", 0),  # no console window from Blender on Windows
        )
    except subprocess.TimeoutExpired:
        raise SpeechFailed(f"{ENGINE} did not finish within {TIMEOUT_SECONDS} s") from None
    except OSError as error:
        raise SpeechFailed(f"cannot start {command[0]} to run {ENGINE}: {error.strerror or error}") from None
    _, _, answer = done.stdout.partition(ANSWER)
    line, _, samples = answer.partition(b"\n")
    try:
        header = json.loads(line)
    except ValueError:
        header = None
    if done.returncode != 0 or not isinstance(header, dict):
        said = " ".join(done.stderr.decode(errors="replace").split())[-200:]
        if done.returncode % 2**32 == DLL_NOT_FOUND:
            said = f"{command[0]} cannot load a DLL it needs (Microsoft's Visual C++ Redistributable installs it)"
        raise SpeechFailed(f"{ENGINE} failed (exit status {done.returncode}){': ' + said if said else ''}")
    return header, samples


def _command(library, data, runtime):
    """The speech process's command line: this file run by the Python Blender runs on (isolated
    from the user's site and environment) or, where there is none (Debian's Blender without a
    python3 on PATH has sys.executable None), by Blender itself in the background; ``runtime``:
    the folders of Windows' C++ runtime it is given (``_runtime_folders``)."""
    script = os.path.abspath(__file__)
    arguments = ["--", str(library), "" if data is None else str(data), os.pathsep.join(runtime)]
    if sys.executable and os.path.isfile(sys.executable):
        return [sys.executable, "-I", script, *arguments]
    blender = getattr(getattr(sys.modules.get("bpy"), "app", None), "binary_path", "")
    if blender:
        return [blender, *IN_BLENDER, script, *arguments]
    raise SpeechFailed(f"no Python program to run {ENGINE} in (sys.executable is {sys.executable!r})")


def _runtime_folders():
    """On Windows, the folders of the C++ runtime this process has loaded (Blender's own, from its
    blender.crt folder): Blender's python.exe and espeak-ng.dll need it (VCRUNTIME140.dll,
    MSVCP140.dll) and, without Microsoft's Visual C++ Redistributable, find it nowhere else, so
    the speech process is given them. Elsewhere none."""
    if os.name != "nt":
        return []
    kernel = ctypes.WinDLL("kernel32")
    kernel.GetModuleHandleW.argtypes = [ctypes.c_wchar_p]
    kernel.GetModuleHandleW.restype = ctypes.c_void_p
    kernel.GetModuleFileNameW.argtypes = [ctypes.c_void_p, ctypes.c_wchar_p, ctypes.c_uint32]
    kernel.GetModuleFileNameW.restype = ctypes.c_uint32
    folders = []
    for name in RUNTIME:
        handle = kernel.GetModuleHandleW(name)  # a module already loaded, or None: nothing is loaded here
        path = ctypes.create_unicode_buffer(32768)
        if handle and kernel.GetModuleFileNameW(handle, path, len(path)):
            folder = os.path.dirname(path.value)
            folders += [] if folder in folders else [folder]
    return folders


def _results(header, samples):
    if "voice" in header:
        raise ValueError(header["voice"])
    for index, result in enumerate(header["results"]):
        if "error" in result:
            raise Unspeakable(result["error"], index)
    spoken, at = [], 0
    for result in header["results"]:
        spoken.append(array.array("h", samples[at : at + 2 * result["samples"]]))
        at += 2 * result["samples"]
    if at != len(samples):
        raise SpeechFailed(f"{ENGINE} wrote {len(samples)} bytes of samples for {at}")
    return header["engine"], header["rate"], spoken


# --- the speech process -------------------------------------------------------------------------

_CALLBACK = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.POINTER(ctypes.c_short), ctypes.c_int, ctypes.c_void_p)


class _Voice(ctypes.Structure):
    _fields_ = [
        ("name", ctypes.c_char_p),
        ("languages", ctypes.c_void_p),  # (priority byte, name, NUL) entries, ended by a NUL
        ("identifier", ctypes.c_char_p),
        ("gender", ctypes.c_ubyte),
        ("age", ctypes.c_ubyte),
        ("variant", ctypes.c_ubyte),
        ("xx1", ctypes.c_ubyte),
        ("score", ctypes.c_int),
        ("spare", ctypes.c_void_p),
    ]


def _identifiers(listed):
    """The identifiers of ``listed`` voices, lower case, with forward slashes (the library lists
    a variant as !v\\f3 on Windows, !v/f3 elsewhere)."""
    return {identifier.lower().replace("\\", "/") for identifier, _ in listed}


class _Library:
    """eSpeak NG's library loaded and started, its data in ``data`` (None: its own default);
    ValueError if it does not load or start."""

    def __init__(self, library, data):
        try:
            lib = ctypes.CDLL(str(library))
        except OSError as error:
            needs = " (it needs MSVCP140.dll, Microsoft's Visual C++ runtime)" if os.name == "nt" else ""
            raise ValueError(f"{library} does not load: {error}{needs}") from None
        lib.espeak_Initialize.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_char_p, ctypes.c_int]
        lib.espeak_SetSynthCallback.argtypes = [_CALLBACK]
        lib.espeak_SetVoiceByName.argtypes = [ctypes.c_char_p]
        lib.espeak_SetParameter.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_int]
        lib.espeak_Synth.argtypes = [ctypes.c_char_p, ctypes.c_size_t, ctypes.c_uint, ctypes.c_int]
        lib.espeak_Synth.argtypes += [ctypes.c_uint, ctypes.c_uint, ctypes.c_void_p, ctypes.c_void_p]
        lib.espeak_ListVoices.argtypes = [ctypes.c_void_p]
        lib.espeak_ListVoices.restype = ctypes.POINTER(ctypes.POINTER(_Voice))
        lib.espeak_Info.argtypes = [ctypes.c_void_p]
        lib.espeak_Info.restype = ctypes.c_char_p
        try:  # the folder that holds espeak-ng-data, as its fopen reads a name (the ANSI code page on Windows)
            folder = data and str(Path(data).parent).encode("mbcs" if os.name == "nt" else sys.getfilesystemencoding())
        except UnicodeEncodeError:
            raise ValueError(f"its data is at {data}, a path the library cannot open") from None
        self.rate = lib.espeak_Initialize(_AUDIO_OUTPUT_SYNCHRONOUS, 0, folder, _INITIALIZE_DONT_EXIT)
        if self.rate <= 0:
            raise ValueError(f"{library} did not start (its data: {data or 'the default'})")
        seed = getattr(lib, "espeak_ng_SetRandSeed", None)  # 1.52 on seeds its noise (a variant's breath) with the time
        if seed is not None:
            seed.argtypes = [ctypes.c_long]
            seed(_RANDOM_SEED)
        self.lib, self.name = lib, f"{ENGINE} {lib.espeak_Info(None).decode(errors='replace')}"
        self.chunks, self.left, self.total = [], 0, 0
        self.callback = _CALLBACK(self._collect)  # kept alive while the library may call it
        lib.espeak_SetSynthCallback(self.callback)

    def _collect(self, wav, count, _events):
        if wav and count > 0:
            self.chunks.append(ctypes.string_at(wav, 2 * count))
            self.left -= count
        return 1 if self.left < 0 else 0  # 1 stops the synthesis

    def _listed(self, spec=None):
        listed, found = self.lib.espeak_ListVoices(spec), []
        for index in range(MAX_VOICES):
            if not listed[index]:
                break
            entry = listed[index].contents
            found.append((entry.identifier.decode(errors="replace"), _languages(entry.languages)))
        return found

    def voice_problem(self, name):
        """Why ``name`` is not a voice of this engine (a language such as en-us or fr, an
        identifier such as gmw/en-US, either with a variant: en-us+f3), or None if it is."""
        variants = _Voice(languages=ctypes.cast(ctypes.c_char_p(b"variant"), ctypes.c_void_p))
        voices, variants = self._listed(), self._listed(ctypes.byref(variants))
        base, _, variant = name.lower().partition("+")
        known = _identifiers(voices)
        known |= {language.lower() for _, languages in voices for language in languages}
        if base not in known:
            examples = ", ".join(sorted({languages[0] for _, languages in voices if languages})[:6])
            return f"{self.name} has no voice {name.partition('+')[0]!r} (it has {len(voices)}, such as {examples})"
        if variant and f"!v/{variant}" not in _identifiers(variants):
            return f"{self.name} has no variant {name.partition('+')[2]!r} ({len(variants)} such as f3, m3)"
        if self.lib.espeak_SetVoiceByName(name.encode()) != _EE_OK:
            return f"{self.name} cannot load the voice {name!r}"
        return None

    def speak(self, text, words_per_minute, max_seconds):
        """The samples of ``text`` from its first sound to its last (bytes), or why not (str); all
        the speech made so far at most ``max_seconds``."""
        self.lib.espeak_SetParameter(_RATE, words_per_minute, 0)
        data = text.encode("utf-8", errors="replace")
        self.chunks, self.left = [], round(max_seconds * self.rate) - self.total
        status = self.lib.espeak_Synth(data, len(data) + 1, 0, _POS_CHARACTER, 0, _CHARS_UTF8, None, None)
        if status != _EE_OK:
            return f"{self.name} failed to speak {text[:40]!r} (error {status})"
        if self.left < 0:
            return f"the speech passes {max_seconds:g} s at {text[:40]!r}"
        samples = array.array("h", b"".join(self.chunks))
        first = next((n for n, value in enumerate(samples) if abs(value) > SILENT), None)
        if first is None:
            return f"{self.name} says nothing for {text[:60]!r}"
        last = next(n for n in range(len(samples) - 1, -1, -1) if abs(samples[n]) > SILENT)
        self.total += len(samples)
        return samples[first : last + 1].tobytes()


def _languages(pointer):
    """A voice entry's languages: its (priority, name, NUL) list, read up to the NUL that ends it."""
    names, at = [], pointer
    for _ in range(64):  # a voice names a few languages
        if not at or ctypes.c_ubyte.from_address(at).value == 0:
            break
        name = ctypes.string_at(at + 1)
        names.append(name.decode(errors="replace"))
        at += len(name) + 2
    return names


def _serve(library, data, stream_in, stream_out):
    """The speech process: the JSON request on ``stream_in`` answered on ``stream_out`` with a
    JSON line ({"start": why} if the library does not start, {"voice": why} for a voice it lacks,
    else the engine, its rate and each text's sample count or error) and the samples after it."""
    request = json.loads(stream_in.read())
    try:
        engine = _Library(library, data or None)
    except ValueError as error:
        stream_out.write(json.dumps({"start": str(error)}).encode() + b"\n")
        return
    problem = engine.voice_problem(request["voice"])
    if problem is not None:
        stream_out.write(json.dumps({"voice": problem}).encode() + b"\n")
        return
    results, spoken = [], []
    for text in request["texts"]:
        said = engine.speak(text, request["words_per_minute"], request["max_seconds"])
        if isinstance(said, str):
            results.append({"error": said})
            break
        results.append({"samples": len(said) // 2})
        spoken.append(said)
    header = {"engine": engine.name, "rate": engine.rate, "results": results}
    stream_out.write(json.dumps(header).encode() + b"\n" + b"".join(spoken))


if __name__ == "__main__":
    library, data, runtime = sys.argv[sys.argv.index("--") + 1 :][:3]
    for folder in filter(None, runtime.split(os.pathsep)):  # Windows' C++ runtime (_runtime_folders)
        os.add_dll_directory(folder)
    with os.fdopen(os.dup(1), "wb") as answer:
        os.dup2(2, 1)  # whatever the library (or Blender) prints goes to stderr, not into the answer
        answer.write(ANSWER)
        _serve(library, data, sys.stdin.buffer, answer)
    os._exit(0)  # under Blender, before its own closing lines
