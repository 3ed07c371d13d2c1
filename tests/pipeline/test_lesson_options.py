"""Render Lesson's settings as the renderer's options: what the renderer's own parser reads."""

import pytest

from qd_addon.pipeline import lesson_options, render
from qd_addon.presentation.captions import subtitle_file


def test_the_settings_are_the_options_the_renderer_reads(tmp_path):
    out = tmp_path / "-lesson.mp4"  # a value beginning with a dash is still a value
    argv = lesson_options.arguments(
        "-i j",
        str(out),
        "CYCLES",
        "PREVIEW",
        (320, 180),
        24,
        {"multiply": 1.5, "hold": 0.0, "trick": 2.0},
    )
    args = render.parse_arguments(argv)
    assert (args.program, args.out, args.engine, args.quality) == ("-i j", out, "cycles", "preview")
    assert (args.resolution, args.fps, args.multiply_seconds, args.trick_seconds) == ((320, 180), 24, 1.5, 2.0)
    assert args.hold_seconds is None and args.reset_seconds is None  # 0: the preset's own
    assert args.narration is None and args.audio is None
    assert args.subtitles == [subtitle_file(out, ".vtt"), subtitle_file(out, ".srt")]


def test_the_files_and_what_is_not_a_setting(tmp_path):
    vtt = tmp_path / "cues.vtt"
    argv = lesson_options.arguments("i", "x.mp4", narration=str(vtt), audio="")
    assert argv[-1] == f"--narration={vtt}" and not any(a.startswith("--audio") for a in argv)
    with pytest.raises(ValueError, match="no pace 'spin'"):
        lesson_options.arguments("i", "x.mp4", pace={"spin": 1.0})
    with pytest.raises(ValueError, match="no setting 'subtitles'"):
        lesson_options.arguments("i", "x.mp4", subtitles="x.srt")


def test_the_voice_and_its_draft(tmp_path):
    """Voice as --voice (the narration's timing written beside the movie's subtitles); Draft
    Narration as --voice-draft beside the output, what the run then writes instead of a movie."""
    out = tmp_path / "lesson.mp4"
    args = render.parse_arguments(lesson_options.arguments("i j", str(out), voice="en-us+f3"))
    assert args.voice == "en-us+f3" and args.voice_draft is None
    assert render.outputs(args) == [
        out,
        subtitle_file(out, ".vtt"),
        subtitle_file(out, ".srt"),
        tmp_path / "captions" / "lesson-narration.vtt",
    ]
    args = render.parse_arguments(lesson_options.arguments("i j", str(out), voice="fr", draft=True))
    assert args.voice == "fr" and args.voice_draft == tmp_path / "lesson-draft.vtt"
    assert render.outputs(args) == [tmp_path / "lesson-draft.vtt", tmp_path / "lesson-draft.wav"]
    assert lesson_options.draft_path(tmp_path / "frames") == tmp_path / "frames-draft.vtt"
    assert not any(a.startswith("--voice") for a in lesson_options.arguments("i j", str(out)))


@pytest.mark.parametrize(
    ("message", "shown"),
    [
        ("--out x.txt: expected a .mp4, .png or .html file", "Output x.txt: expected a .mp4, .png or .html file"),
        ("--hold-seconds must be at most 60", "Hold Seconds must be at most 60"),
        ("--narration a.vtt: no cues", "Narration a.vtt: no cues"),
        ("--voice xx: eSpeak NG has no voice 'xx'", "Voice xx: eSpeak NG has no voice 'xx'"),
        ("--voice-draft d.vtt: d.wav is a folder", "Draft Narration d.vtt: d.wav is a folder"),
        ("--frames 1:2 and --out-of-reach", "--frames 1:2 and --out-of-reach"),  # not the dialog's: left
    ],
)
def test_messages_name_the_dialogs_settings(message, shown):
    assert lesson_options.in_the_interface(message) == shown
