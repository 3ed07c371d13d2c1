"""Writing the lesson page, a web twin (--out x.html), with the movie's captions, readout and the
narration's sound, and the live page (--live).

The twin itself is made by the add-on's ``qd_addon.exports.web_twin`` (the add-on's Export Web Twin
operator writes the same page, with the three.js vendored in the extension); this module makes
the page's sound from --audio, shows the progress and turns bad input into usage errors.
"""

import contextlib
import io
import subprocess
import sys

from .. import safe_write
from ..exports import live_page, web_twin
from ..presentation import pacing
from . import output, presets, readout_glyphs
from .cli import UsageError
from .progress import Progress

#: The page's sound: MP3 (every browser plays it), one channel at 64 kbit/s, a voice's quality.
SOUND_RATE, SOUND_BITRATE = 44_100, 64_000
SOUND_TOLERANCE = 0.1  # seconds the MP3 may differ in length from the recording (its frames' padding)


def page_sound(audio, seconds, out, use_ffmpeg=None):
    """The recording ``audio`` (a path, ``seconds`` long) as the page's sound, MP3 bytes: encoded
    by imageio-ffmpeg's ffmpeg (or, where there is none or ``use_ffmpeg`` is False, Blender's
    audio library) under a temporary name beside ``out``, decoded back to its length, then
    read and removed. WriteFailed naming ``out`` if it cannot be made or does not decode."""
    partial = safe_write.temporary(out.with_suffix(".mp3"))  # its suffix names its kind to the decoders
    try:
        try:
            if use_ffmpeg is not False and _ffmpeg() is not None:
                command = [_ffmpeg(), "-y", "-loglevel", "error", "-i", output.ffmpeg_path(audio), "-vn", "-ac", "1"]
                command += ["-ar", str(SOUND_RATE), "-c:a", "libmp3lame", "-b:a", str(SOUND_BITRATE), "-f", "mp3"]
                result = subprocess.run([*command, output.ffmpeg_path(partial)], capture_output=True, text=True)
                if result.returncode:
                    raise ValueError(" ".join(result.stderr.split())[-300:])
            else:
                import aud

                aud.Sound(str(audio)).write(
                    str(partial),
                    rate=SOUND_RATE,
                    channels=aud.CHANNELS_MONO,
                    format=aud.FORMAT_S16,
                    container=aud.CONTAINER_MP3,
                    codec=aud.CODEC_MP3,
                    bitrate=SOUND_BITRATE,
                )
            made = output.audio_seconds(partial)
        except Exception as error:  # an ffmpeg's message, aud.error, a file that does not decode
            raise safe_write.WriteFailed(f"{out}: the page's sound from {audio} did not encode: {error}") from None
        if abs(made - seconds) > SOUND_TOLERANCE:
            raise safe_write.WriteFailed(
                f"{out}: the page's sound from {audio} decodes to {made:.2f} s, the recording is {seconds:.2f} s"
            )
        return partial.read_bytes()
    finally:
        safe_write.discard(partial)


def _ffmpeg():
    try:
        import imageio_ffmpeg
    except ImportError:
        return None
    return imageio_ffmpeg.get_ffmpeg_exe()


def write_twin(scene, preset, animated, out, verbose=False, narration=None, audio=None, audio_seconds=None):
    """The twin of a built scene at ``out`` (.html, and its captions beside it); the paths written.

    The captions are the animated lesson's (the movie's own cues) and the page's readout prints
    what the movie's readout objects show: both lines for one belt, q alone for several. With a
    ``narration`` (its cues) the page shows them as subtitles and they go beside it, as beside a
    movie; ``audio`` (a recording, ``audio_seconds`` long) becomes the page's sound
    (``page_sound``). The glTF exporter's log lines are kept out of the terminal unless
    ``verbose``."""
    fps = scene.render.fps / scene.render.fps_base
    lines = 2 if len(animated.belts) == 1 else 1
    angles = animated.belts[0].qd.readout_angles if animated.belts else "radians"
    sound = page_sound(audio, audio_seconds, out) if audio is not None else None
    subtitles = (
        presets.cues_between(animated, scene.frame_start, scene.frame_end, fps, narration) if narration else None
    )
    try:
        with output.quiet(verbose):  # Blender's own lines; its Python stdout still reaches the terminal
            terminal = sys.stdout  # the progress goes here while the exporter's Python lines are hidden
            baking = _Sampling(scene.frame_end - scene.frame_start + 1, terminal)

            def phase(text):
                print(text, file=terminal, flush=True)

            with _python_log_hidden(verbose), readout_glyphs.paused(scene):
                written = web_twin.write(
                    scene,
                    out,
                    title=f"qd: {preset.description}",
                    caption=preset.title,
                    cues=presets.cues_between(animated, scene.frame_start, scene.frame_end, fps),
                    readout=lambda w: readout_glyphs.text(w, lines, angles),
                    frame_done=baking.frame_done,
                    phase=phase,
                    pace=animated.schedule.pace if animated.schedule is not None else None,
                    subtitles=subtitles,
                    sound=sound,
                )
            return written
    except ValueError as error:
        raise UsageError(f"--out {out}: {error}") from None


class _Sampling:
    """The twin's sampling of its frames as a progress line, timed from the first frame sampled
    (not from the bounds checked before it)."""

    def __init__(self, frames, stream):
        self.frames, self.stream, self.progress = frames, stream, None

    def frame_done(self):
        if self.progress is None:
            self.progress = Progress(self.frames, stream=self.stream, phase="baking the web twin:")
        self.progress.frame_done()
        if self.progress.done == self.frames:
            self.progress.finish()


@contextlib.contextmanager
def _python_log_hidden(verbose):
    """What the glTF exporter prints from Python ("INFO: ...") hidden unless ``verbose``."""
    if verbose:
        yield
        return
    log = io.StringIO()
    with contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
        yield


def write_live(scene, animated, out, program=""):
    """The live page of a built scene at ``out`` (one .html file), written under a temporary
    name, read back, then renamed; UsageError for a scene the page cannot show."""
    try:
        pace = animated.schedule.pace if animated.schedule is not None else pacing.Pace()
        data = live_page.scene_data(scene, pace, program)
        html = live_page.page(data, "qd: the quaternion demonstrator, live")
    except ValueError as error:
        raise UsageError(f"--out {out}: {error}") from None
    with safe_write.writing(out) as partial:
        partial.write_text(html, encoding="utf-8", newline="\n")
        partial.chmod(0o644)
        try:
            live_page.verify(partial)
        except ValueError as error:
            raise safe_write.Damaged(str(error)) from None
        safe_write.replace(partial, out)
    return [out]
