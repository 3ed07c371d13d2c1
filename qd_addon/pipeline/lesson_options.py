"""Render Lesson's settings as the renderer's options (``render``'s command line), and the
renderer's messages in the interface's words (its settings' names for its options): its Voice
is --voice, its Draft Narration --voice-draft beside the output. No bpy."""

import re
from pathlib import Path

DRAFT_SUFFIX = "-draft.vtt"  # the Draft Narration beside the output: lesson-draft.vtt, its sound lesson-draft.wav
PACE = ("multiply", "hold", "trick", "reset", "pause")  # --NAME-seconds
LABELS = {
    "--program": "Program",
    "--out": "Output",
    "--engine": "Engine",
    "--quality": "Quality",
    "--resolution": "Resolution",
    "--fps": "Frame Rate",
    "--narration": "Narration",
    "--audio": "Audio",
    "--voice": "Voice",
    "--voice-draft": "Draft Narration",
    **{f"--{name}-seconds": f"{name.title()} Seconds" for name in PACE},
}
OPTION = re.compile(r"--[a-z]+(?:-[a-z]+)*")


def arguments(
    program,
    out,
    engine="workbench",
    quality="final",
    resolution=(1280, 720),
    fps=30,
    pace=None,
    voice="",
    draft=False,
    **files,
):
    """The renderer's options for these settings. ``pace``: {name: seconds} for PACE's names, 0
    (or missing) for the preset's own; ``voice``: a voice's name for the drafted voice (--voice),
    empty for none; ``draft``: instead of rendering, the voice's narration written beside ``out``
    (``draft_path``: --voice-draft); ``files``: ``narration`` and ``audio``, each a path or empty
    for none. Each value is joined to its option (``--program=-i j``: a value may begin with a
    dash)."""
    argv = [
        f"--program={program}",
        f"--out={out}",
        f"--engine={engine.lower()}",
        f"--quality={quality.lower()}",
        f"--resolution={resolution[0]}x{resolution[1]}",
        f"--fps={fps}",
    ]
    for name, seconds in (pace or {}).items():
        if name not in PACE:
            raise ValueError(f"no pace {name!r}: expected one of {', '.join(PACE)}")
        if seconds:
            argv.append(f"--{name}-seconds={seconds:g}")
    for name in ("narration", "audio"):
        if files.get(name):
            argv.append(f"--{name}={files[name]}")
    unknown = set(files) - {"narration", "audio"}
    if unknown:
        raise ValueError(f"no setting {sorted(unknown)[0]!r}")
    if voice:
        argv.append(f"--voice={voice}")
    if draft and out:
        argv.append(f"--voice-draft={draft_path(out)}")
    return argv


def draft_path(out):
    """Where Draft Narration writes the voice's narration for the output ``out`` (its WAV beside it)."""
    out = Path(out)
    return out.with_name(out.stem + DRAFT_SUFFIX)


def in_the_interface(message):
    """``message`` with the options it names replaced by the settings' names: '--out x.txt:
    expected...' as 'Output x.txt: expected...'."""
    return OPTION.sub(lambda match: LABELS.get(match.group(), match.group()), message)
