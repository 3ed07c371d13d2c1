"""The lesson page's data (--out x.html), without a browser: its held states are the lesson's holds,
its sound is the recording (decoded back, clicks where they were, by both encoders), the
narration goes beside it, a moving camera's path is Blender's camera, and what taking over needs
places the tag where Blender does. The page in a browser: tests/web/test_lesson.py."""

import subprocess
import sys
import wave

import bpy
import imageio_ffmpeg
import numpy as np
import pytest
from mathutils import Matrix, Quaternion

from qd_addon import safe_write
from qd_addon.blender import lookup
from qd_addon.core import belt as core_belt
from qd_addon.core import quat
from qd_addon.exports import web_twin
from qd_addon.pipeline import render, web
from qd_addon.pipeline import scene as pipeline_scene
from qd_addon.presentation import captions, pacing
from qd_addon.presentation.program import parse
from tests.pipeline.conftest import write_wav
from tests.pipeline.test_narration import PROGRAM, SPOKEN, recording  # noqa: F401 - the recording fixture

TINY = ["--resolution", "64x36"]
CLICK_RATE = 22050
CLICKS = (0.5, 1.0, 2.25, 2.9)  # seconds


def holds_of(timeline):
    """The timeline's held states as frames (frame 1 is index 0): from each segment's arrival
    to its last frame, a pause's merged with the state it keeps."""
    spans = []
    for segment in timeline.segments:
        start, end = segment.still + 1, segment.end
        if spans and start <= spans[-1][1] + 1:
            spans[-1][1] = max(spans[-1][1], end)
        elif end > start:
            spans.append([start, end])
    return spans


def test_the_held_states_are_the_lessons_holds():
    """held() over a timeline's frames (moving: w or q differs from the frame before) gives the
    segments' holds: each state from the frame it is reached to the frame before the next move."""
    timeline = pacing.schedule(parse("k k trick pause hold:j:270 pause:0.5 reset i"), pacing.Pace())
    moving = [False] + [
        not (np.array_equal(timeline.w[n], timeline.w[n - 1]) and np.array_equal(timeline.q[n], timeline.q[n - 1]))
        for n in range(1, timeline.frames)
    ]
    frames = list(range(1, timeline.frames + 1))
    assert web_twin.held(frames, moving) == holds_of(timeline)
    assert web_twin.held([1, 2, 3], [False, True, True]) == [[3, 3]]  # the last frame, even moving into it


def test_a_pages_held_states_are_its_lessons(tmp_path):
    out = tmp_path / "lesson.html"
    assert render.main([*TINY, "--program", "i j k trick", "--out", str(out)]) == 0
    state = web_twin.read_page(out.read_text(encoding="utf-8"))[2]
    keyed = captions.readable(pacing.schedule(parse("i j k trick"), pacing.Pace()))  # as the lesson is keyed
    expected = holds_of(keyed)
    for span in expected:  # a move's caption is read over the still tag before it moves: held too
        while span[1] < keyed.frames and all(np.array_equal(a[span[1]], a[span[1] - 1]) for a in (keyed.w, keyed.q)):
            span[1] += 1
    assert state["holds"][:-1] == expected[:-1]
    assert state["holds"][-1] == [expected[-1][0], state["frame_end"]]  # the closing hold runs to the end


@pytest.mark.parametrize(
    ("extra", "angles", "at_k"),
    [
        ([], "radians", "= e^((\u03c0/2)k)"),
        (["--readout-angles", "degrees"], "degrees", "= e^((180.0\u00b0/2)(+0.000i + 0.000j + 1.000k))"),
    ],
)
def test_a_pages_readout_is_written_as_the_command_line_asks(tmp_path, extra, angles, at_k):
    """The page's typeset readout is told the form (radians unless --readout-angles degrees) and
    each frame's text is the movie's in it: at q = k (w = (pi/2)k) the class's e^((pi/2)k), or the
    angle in degrees."""
    out = tmp_path / "lesson.html"
    assert render.main([*TINY, "--program", "k", *extra, "--out", str(out)]) == 0
    state = web_twin.read_page(out.read_text(encoding="utf-8"))[2]
    assert state["readout_angles"] == angles
    assert state["states"][state["belts"][0]][-1]["readout"] == "q = +0.000 + 0.000i + 0.000j + 1.000k\n" + at_k


def clicks(path, seconds=3.2):
    """A recording of short clicks at CLICKS (16-bit mono)."""
    samples = np.zeros(int(seconds * CLICK_RATE), dtype=np.int16)
    for at in CLICKS:
        samples[int(at * CLICK_RATE) : int(at * CLICK_RATE) + 40] = 20000
    write_wav(path, samples, CLICK_RATE)
    return seconds


def decoded(mp3, folder):
    """The MP3's samples as ffmpeg decodes them, at 44.1 kHz, and their rate."""
    path = folder / "decode-me.mp3"
    path.write_bytes(mp3)
    raw = subprocess.run(
        [imageio_ffmpeg.get_ffmpeg_exe(), "-loglevel", "error", "-i", str(path), "-f", "s16le", "-ac", "1", "-"],
        capture_output=True,
        check=True,
    ).stdout
    return np.frombuffer(raw, dtype=np.int16) / 32768.0, 44100


def onsets(samples, rate):
    loud = np.nonzero(np.abs(samples) > 0.2)[0]
    return [loud[0] / rate] + [b / rate for a, b in zip(loud, loud[1:]) if b - a > rate // 10]


@pytest.mark.parametrize("use_ffmpeg", [True, False], ids=["imageio-ffmpeg", "blender-audio"])
def test_the_pages_sound_is_the_recording_with_each_click_where_it_was(tmp_path, use_ffmpeg):
    seconds = clicks(tmp_path / "clicks.wav")
    if not use_ffmpeg and not bpy.app.build_options.audaspace:  # the bpy module of 4.2 has no audio library
        with pytest.raises(safe_write.WriteFailed, match="did not encode"):
            web.page_sound(tmp_path / "clicks.wav", seconds, tmp_path / "lesson.html", use_ffmpeg=False)
        assert sorted(p.name for p in tmp_path.iterdir()) == ["clicks.wav"]
        return
    mp3 = web.page_sound(tmp_path / "clicks.wav", seconds, tmp_path / "lesson.html", use_ffmpeg=use_ffmpeg)
    assert mp3[:3] == b"ID3" or (mp3[0] == 0xFF and mp3[1] & 0xE0 == 0xE0)  # an MP3 stream
    samples, rate = decoded(mp3, tmp_path)
    assert abs(len(samples) / rate - seconds) <= web.SOUND_TOLERANCE
    np.testing.assert_allclose(onsets(samples, rate), CLICKS, atol=0.005)
    assert len(mp3) <= 1.1 * web.SOUND_BITRATE / 8 * seconds + 2000  # 64 kbit/s
    assert sorted(p.name for p in tmp_path.iterdir()) == ["clicks.wav", "decode-me.mp3"]  # no temporary left


@pytest.mark.parametrize("encoder", ["imageio-ffmpeg", "blender-audio"])
def test_a_narrated_page_shows_the_narration_plays_its_sound_and_keeps_the_words_beside_it(
    tmp_path,
    recording,  # noqa: F811 - the fixture
    monkeypatch,
    capsys,
    encoder,
):
    folder, cues, seconds = recording
    out = tmp_path / "lesson.html"
    arguments = [*TINY, "--program", PROGRAM, "--narration", str(folder / "narration.vtt")]
    arguments += ["--audio", str(folder / "voice.wav"), "--out", str(out)]
    if encoder == "blender-audio":  # as under blender -b -P without the pipeline's packages
        monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)
        if not bpy.app.build_options.audaspace:  # the bpy module of 4.2: refused before any work, saying why
            assert render.main(arguments) == 2
            assert "no audio library" in capsys.readouterr().err and list(tmp_path.iterdir()) == []
            return
    assert render.main(arguments) == 0
    monkeypatch.delitem(sys.modules, "imageio_ffmpeg", raising=False)
    html = out.read_text(encoding="utf-8")
    subtitles, sound = web_twin.read_narration(html)
    state = web_twin.read_page(html)[2]
    assert [cue.text for cue in captions.parse_subtitles(subtitles)] == list(SPOKEN)
    assert [(c.start, c.end) for c in captions.parse_subtitles(subtitles)] == [(c.start, c.end) for c in cues]
    beside = captions.parse_subtitles(web_twin.captions_path(out).read_text(encoding="utf-8"))
    assert beside == captions.parse_subtitles(subtitles)  # beside the page, as beside a movie: the narration
    assert state["sound"]["type"] == "audio/mpeg" and state["sound"]["bytes"] == len(sound)
    samples, rate = decoded(sound, tmp_path)
    assert abs(len(samples) / rate - seconds) <= web.SOUND_TOLERANCE
    with wave.open(str(folder / "voice.wav")) as voice:
        spoken = np.frombuffer(voice.readframes(voice.getnframes()), dtype=np.int16) / 32768.0
    first_word = np.argmax(np.abs(spoken) > 0.05) / voice.getframerate()
    assert abs(np.argmax(np.abs(samples) > 0.05) / rate - first_word) <= 0.01  # the voice starts when it did
    assert state["frame_end"] / state["fps"] >= seconds  # the lesson lasts as long as its sound
    at = html.index('id="qd-sound">') + 40
    tampered = html[:at] + ("A" if html[at] != "A" else "B") + html[at + 1 :]  # one character of the sound's base64
    with pytest.raises(ValueError, match="sound does not read back"):
        web_twin.check_page(tampered, state["frame_end"] - state["frame_start"] + 1)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["captions", "decode-me.mp3", "lesson.html"]
    assert [p.name for p in (tmp_path / "captions").iterdir()] == ["lesson.vtt"]


@pytest.mark.parametrize("out, extra", [("x.png", []), ("x.html", ["--live"])])
def test_sound_is_refused_where_it_cannot_go(tmp_path, capsys, out, extra):
    seconds = clicks(tmp_path / "clicks.wav")
    assert seconds > 0
    assert render.main([*TINY, "--audio", str(tmp_path / "clicks.wav"), *extra, "--out", str(tmp_path / out)]) == 2
    message = capsys.readouterr().err.strip().splitlines()
    assert (
        len(message) == 1 and "only a movie (--out x.mp4) or a lesson page (--out x.html) carries sound" in message[0]
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["clicks.wav"]


def y_up_matrix(matrix):
    """A Blender world matrix in glTF's Y-up world, as the exporter turns the scene."""
    turn = Matrix(((1, 0, 0, 0), (0, 0, 1, 0), (0, -1, 0, 0), (0, 0, 0, 1)))
    return turn @ matrix


def test_an_orbiting_cameras_path_is_blenders_camera_and_a_fixed_one_has_none(tmp_path):
    built, _, _ = pipeline_scene.build_scene(
        pipeline_scene.SceneOptions(program="i", camera="orbit", resolution=(64, 36))
    )
    parts = web_twin.twin_parts(built)
    path = parts.state["camera_path"]
    assert len(path) == built.frame_end - built.frame_start + 1
    moved = 0
    for frame in range(built.frame_start, built.frame_end + 1, 7):
        built.frame_set(frame)
        expected = y_up_matrix(built.camera.matrix_world.copy())
        x, y, z, qx, qy, qz, qw = path[frame - built.frame_start]
        np.testing.assert_allclose([x, y, z], expected.translation, atol=1e-5)
        rotation = Quaternion((qw, qx, qy, qz)).to_matrix()
        np.testing.assert_allclose(np.array(rotation), np.array(expected.to_3x3().normalized()), atol=1e-5)
        moved += np.linalg.norm(np.array([x, y, z]) - np.array(path[0][:3])) > 1e-3
    assert moved >= 2  # the swing is there
    fixed, _, _ = pipeline_scene.build_scene(pipeline_scene.SceneOptions(program="i", resolution=(64, 36)))
    assert web_twin.twin_parts(fixed).state["camera_path"] is None


def test_taking_over_places_the_tag_where_blender_does_and_names_the_nodes_it_moves(tmp_path):
    """The page draws a live state's tag at the belt's world matrix, moved to the spine's end
    x(1) (eq. 14) and turned by q (what assets/web/demonstrator.js's tagPose does): that is where
    Blender's evaluated tag is at every frame of the lesson, so taking over starts where it was."""
    built, _, animated = pipeline_scene.build_scene(
        pipeline_scene.SceneOptions(program="i -k hold:j:270", resolution=(64, 36))
    )
    parts = web_twin.twin_parts(built, pace=animated.schedule.pace)
    live = parts.state["live"]
    belt = animated.belts[0]
    tag = lookup.tag_of(belt)
    placement = Matrix(live["shape"]["matrix"])
    assert np.allclose(np.array(placement), np.array(belt.matrix_world))
    states = parts.state["states"][belt.name]
    for frame in range(built.frame_start, built.frame_end + 1, 5):
        built.frame_set(frame)
        w = states[frame - built.frame_start]["w"]
        end = core_belt.free_ends(w, live["shape"]["length"])
        q = quat.exp_of_floats(w)
        expected = placement @ Matrix.Translation(tuple(np.ravel(end))) @ Quaternion(tuple(q)).to_matrix().to_4x4()
        np.testing.assert_allclose(np.array(tag.matrix_world), np.array(expected), atol=1e-5, err_msg=str(frame))
    glb_nodes = {node["name"] for node in web_twin.read_glb(parts.glb)[0]["nodes"]}
    assert set(live["belt_nodes"]) | set(live["tag_nodes"]) <= glb_nodes
    assert [parts.state["nodes"][n] for n in live["tag_nodes"]] == [tag.name]
    assert {parts.state["nodes"][n] for n in live["belt_nodes"]} == {belt.name}
    assert live["pace"]["multiply_seconds"] == animated.schedule.pace.multiply_seconds
    assert live["settings"] == {
        "epsilon": pytest.approx(belt.qd.epsilon),
        "s_max": pytest.approx(belt.qd.s_max),
        "belt_trick": "automatic",
    }
    assert bpy.context.scene == built
