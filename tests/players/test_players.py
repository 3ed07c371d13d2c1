"""Each caption once, in any player: with the captions burnt in (the default) neither mpv nor VLC
loads a subtitle file by itself; with ``--captions soft`` the movie has no captions in its
picture and one subtitle track of its own (mov_text), which mpv selects, and the same cues as the
subtitle files written for it. Measured with Debian's players, ffprobe and ffmpeg."""

import json
import shutil
import subprocess

import numpy as np
import pytest

from qd_addon.presentation import captions
from tests.players.conftest import mpv_tracks, readable_by_all, vlc_subtitles


@pytest.fixture(scope="module")
def as_before(movies, shared_folder):
    """The burnt movie with its SubRip file where qd wrote it before (beside it, and in subs/), to
    show the measures see a subtitle file that a player loads."""
    folder = shared_folder / "before"
    (folder / "subs").mkdir(parents=True)
    movie = folder / "burnt.mp4"
    shutil.copy(movies["burnt"], movie)
    srt = captions.subtitle_file(movies["burnt"], ".srt")
    shutil.copy(srt, folder / "burnt.srt")
    shutil.copy(srt, folder / "subs" / "burnt.srt")
    readable_by_all(shared_folder)
    return movie


def test_the_subtitles_are_written_in_the_captions_folder(movies):
    folder = movies["burnt"].parent
    assert sorted(p.name for p in folder.iterdir()) == ["burnt.mp4", "captions", "soft.mp4"]
    names = sorted(p.name for p in (folder / "captions").iterdir())
    assert names == ["burnt.srt", "burnt.vtt", "soft.srt", "soft.vtt"]


@pytest.mark.parametrize("sub_auto", ["exact", "fuzzy", "all"])
def test_mpv_loads_no_subtitle_file_for_a_movie_with_its_captions_burnt_in(movies, as_before, sub_auto):
    tracks, selected = mpv_tracks(movies["burnt"], sub_auto)
    assert len(tracks) == 1 and "--vid=1" in tracks[0] and selected == "no", tracks
    before, _ = mpv_tracks(as_before, sub_auto)
    assert any("--sid=" in line and "external" in line for line in before), before


@pytest.mark.parametrize("fuzzy", [3, 1])
def test_vlc_loads_no_subtitle_file_for_a_movie_with_its_captions_burnt_in(movies, as_before, fuzzy):
    loaded, looked = vlc_subtitles(movies["burnt"], fuzzy)
    assert loaded == [] and looked, looked
    before, looked_before = vlc_subtitles(as_before, fuzzy)
    assert {path.rsplit("/", 2)[-2] for path in before} >= {"before", "subs"}, (before, looked_before)


def ffprobe_streams(movie):
    result = subprocess.run(
        ["ffprobe", "-v", "error", "-show_streams", "-of", "json", str(movie)],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(result.stdout)["streams"]


def cues_of_track(movie):
    result = subprocess.run(
        ["ffmpeg", "-v", "error", "-i", str(movie), "-map", "0:s:0", "-f", "srt", "-"],
        capture_output=True,
        text=True,
        check=True,
    )
    return captions.parse_subtitles(result.stdout.replace("\r\n", "\n"))


def test_a_soft_movie_carries_its_captions_as_its_own_subtitle_track(movies):
    streams = ffprobe_streams(movies["soft"])
    subtitles = [stream for stream in streams if stream["codec_type"] == "subtitle"]
    assert len(subtitles) == 1 and subtitles[0]["codec_name"] == "mov_text"
    assert subtitles[0]["tags"]["language"] == "eng" and subtitles[0]["disposition"]["default"] == 1
    assert not [stream for stream in ffprobe_streams(movies["burnt"]) if stream["codec_type"] == "subtitle"]
    written = captions.parse_subtitles(captions.subtitle_file(movies["soft"], ".srt").read_text(encoding="utf-8"))
    assert [(c.start, c.end, c.text) for c in cues_of_track(movies["soft"])] == [
        (c.start, c.end, c.text) for c in written
    ]
    tracks, selected = mpv_tracks(movies["soft"], "exact")
    (track,) = [line for line in tracks if "--sid=" in line]
    assert "external" not in track and "mov_text" in track and selected != "no", tracks


def caption_band(movie, tmp_path):
    """The top 15 % of the movie's frame at 1 s (where the captions are burnt in), decoded by ffmpeg, RGB 0..255."""
    raw = subprocess.run(
        [
            "ffmpeg",
            "-v",
            "error",
            "-ss",
            "1",
            "-i",
            str(movie),
            "-frames:v",
            "1",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgb24",
            "-",
        ],
        capture_output=True,
        check=True,
    ).stdout
    frame = np.frombuffer(raw, np.uint8).reshape(180, 320, 3).astype(float)
    return frame[:27]


def test_a_soft_movie_has_no_captions_in_its_picture(movies, tmp_path):
    burnt, soft = (caption_band(movies[kind], tmp_path) for kind in ("burnt", "soft"))
    backdrop = np.median(soft.reshape(-1, 3), axis=0)
    assert np.abs(soft - backdrop).max() <= 6  # the plain backdrop only
    assert (np.abs(burnt - backdrop).max(axis=2) > 60).sum() >= 20  # the caption's dark strokes
