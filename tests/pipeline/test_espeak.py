"""eSpeak NG through ctypes in a process of its own: the engine espeakng-loader ships (in a
checkout) and qd's wheel of it (in the extension) found first, its voices, speech measured on its
samples (length, loudness, silence), the same samples for the same request, the system's library
where the package's is missing, and what it refuses."""

import ctypes.util
import os
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

from qd_addon.pipeline import espeak

COUNTING = "one, two, three, four, five, six, seven, eight, nine, ten"


def loudness(samples):
    return float(np.sqrt(np.mean(np.square(np.asarray(samples, dtype=np.float64)))))


def test_the_engine_is_the_one_espeakng_loader_ships():
    import espeakng_loader

    library, data = espeak.library_paths()[0]
    assert library.parent == Path(espeakng_loader.__file__).parent and (data / "voices").is_dir()
    engine, rate, parts = espeak.speak([COUNTING])
    assert engine.startswith("eSpeak NG 1.52") and rate == 22050


def test_qd_s_wheel_of_the_engine_is_found_first(tmp_path, monkeypatch):
    """The folder the extension's wheel installs (qd_espeak_ng: the library and espeak-ng-data,
    no code) on the path before espeakng-loader's: the one that speaks."""
    import espeakng_loader

    loader = Path(espeakng_loader.__file__).parent
    bundled = tmp_path / "qd_espeak_ng"
    bundled.mkdir()
    shutil.copy(loader / espeak.library_name(), bundled)
    shutil.copytree(loader / "espeak-ng-data", bundled / "espeak-ng-data")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(espeak, "_chosen", None)
    assert espeak.library_paths()[:2] == [
        (bundled / espeak.library_name(), bundled / "espeak-ng-data"),
        (loader / espeak.library_name(), loader / "espeak-ng-data"),
    ]
    engine, _, (part,) = espeak.speak([COUNTING])
    assert espeak._chosen[0].parent == bundled and engine.startswith("eSpeak NG 1.52") and len(part) > 22050


def test_ten_words_last_as_long_as_ten_words_at_the_rate_asked():
    """150 words a minute: ten words (and nine commas' pauses) in 3 to 8 s; at 300 words a minute
    at most two thirds of that. The speech starts and ends on sound, and is loud enough to hear."""
    _, rate, (slow,) = espeak.speak([COUNTING], words_per_minute=150)
    _, _, (fast,) = espeak.speak([COUNTING], words_per_minute=300)
    assert 3.0 <= len(slow) / rate <= 8.0, len(slow) / rate
    assert len(fast) <= 2 / 3 * len(slow)
    for edge in (slow[:1], slow[-1:]):
        assert abs(edge[0]) > espeak.SILENT
    assert loudness(slow) > 1000  # of 32767


def test_the_same_request_gives_the_same_samples():
    """A request's utterances, in order, are the same sample for sample in another request: the
    library's state carries over from one utterance to the next (the second 'k squared' differs
    from the first), and each request starts it afresh. A variant that breathes (f3: noise, which
    eSpeak NG 1.52 seeds with the clock's second) too, a second later."""
    texts = ["belt trick: k squared", "k squared"]
    first, second = (espeak.speak(texts)[2] for _ in range(2))
    assert [part.tobytes() for part in first] == [part.tobytes() for part in second]
    (alone,) = espeak.speak(["k squared"])[2]
    assert alone.tobytes() != first[1].tobytes()
    (breathed,) = espeak.speak(texts[:1], "en-us+f3")[2]
    time.sleep(1.1)  # into another second
    assert espeak.speak(texts[:1], "en-us+f3")[2][0].tobytes() == breathed.tobytes()


def test_a_variant_speaks_in_another_voice():
    """en-us+f3 is a higher voice: more of its samples' sign changes a second (a rough pitch)."""

    def crossings(samples):
        values = np.asarray(samples, dtype=np.int32)
        return np.count_nonzero(np.diff(np.sign(values)) != 0) / len(values)

    (plain,) = espeak.speak([COUNTING])[2]
    (variant,) = espeak.speak([COUNTING], "en-us+f3")[2]
    assert crossings(variant) > 1.2 * crossings(plain)


@pytest.mark.parametrize(
    ("voice", "expected"),
    [
        ("xx", "has no voice 'xx'"),
        ("en-us+zz", "has no variant 'zz'"),
        ("../voices/en", "is not a voice name"),
        ("en us", "is not a voice name"),
    ],
)
def test_an_unknown_voice_is_refused(voice, expected):
    with pytest.raises(ValueError, match=expected):
        espeak.speak(["hello"], voice)


def test_a_text_it_says_nothing_for_is_named_by_its_place():
    with pytest.raises(espeak.Unspeakable, match=r"says nothing for '\.\.\.'") as refused:
        espeak.speak(["hello", "...", "again"])
    assert refused.value.index == 1


def test_too_much_to_say_is_refused():
    with pytest.raises(espeak.Unspeakable, match="characters to say at once") as refused:
        espeak.speak(["hello", "a" * (espeak.MAX_TEXT_CHARACTERS + 1)])
    assert refused.value.index == 1
    with pytest.raises(espeak.Unspeakable, match="passes 2 s") as refused:
        espeak.speak([COUNTING, COUNTING], max_seconds=2.0)
    assert refused.value.index == 0


def test_without_the_package_the_systems_library_speaks(monkeypatch):
    """Debian's libespeak-ng1 (the espeak-ng package's library), tried after a library that does not load."""
    system = ctypes.util.find_library("espeak-ng")
    assert system, "Debian's libespeak-ng1 is needed: apt-get install espeak-ng"
    monkeypatch.setattr(espeak, "_chosen", None)
    monkeypatch.setattr(espeak, "library_paths", lambda: [(Path("/nonexistent/libespeak-ng.so"), None), (system, None)])
    engine, rate, (part,) = espeak.speak([COUNTING])
    assert engine.startswith("eSpeak NG 1.5") and rate == 22050 and 3.0 <= len(part) / rate <= 8.0


def test_no_engine_installed_says_what_to_install(monkeypatch):
    monkeypatch.setattr(espeak, "_chosen", None)
    monkeypatch.setattr(espeak, "library_paths", lambda: [(Path("/nonexistent/libespeak-ng.so"), None)])
    with pytest.raises(ValueError, match=r"no offline speech engine is installed .*pip install espeakng-loader"):
        espeak.speak(["hello"])


def test_a_speech_process_that_cannot_start_fails(tmp_path, monkeypatch):
    """A Python that does not run; no Python at all under the bpy module, which has no Blender
    binary to run the speech in instead."""
    unrunnable = tmp_path / "python"
    unrunnable.write_bytes(b"")
    os.chmod(unrunnable, 0o600)
    monkeypatch.setattr(espeak.sys, "executable", str(unrunnable))
    with pytest.raises(espeak.SpeechFailed, match=f"cannot start {unrunnable} to run eSpeak NG"):
        espeak.speak(["hello"])
    monkeypatch.setattr(espeak.sys, "executable", None)
    with pytest.raises(espeak.SpeechFailed, match="no Python program to run eSpeak NG in"):
        espeak.speak(["hello"])


def test_a_variant_is_found_as_windows_lists_it():
    """eSpeak NG lists a variant as !v\\f3 on Windows (its folder's separator), !v/f3 elsewhere."""
    assert espeak._identifiers([("!v\\f3", ()), ("gmw/en-US", ("en-us",))]) == {"!v/f3", "gmw/en-us"}
