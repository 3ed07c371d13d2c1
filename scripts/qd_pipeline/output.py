"""Writing what --out asks for: an H.264 movie, one still, or a folder of numbered PNG frames,
and the farm-ready .blend. This is the one place where outputs are written: each is rendered
under a temporary name beside its final one, checked (a movie decoded by Blender's reader for
its frame count and size, PNGs read back whole, a .blend's structure and scenes), and only then
renamed over the previous output (see ``safe_write``); a failure keeps the previous output."""

import contextlib
import hashlib
import os
import re
import subprocess
import sys
import tempfile

import bpy
import numpy as np

from qd_addon.exports import safe_write
from qd_addon.presentation import captions

from .bake import bake_scene
from .cli import UsageError
from .progress import Progress

SHAPED_ROLES = ("BELT", "DIRAC_BELTS", "PATHS_CURVE")  # objects whose points the add-on writes each frame

FRAME_NAME = re.compile(r"frame_\d{4,}\.png")


def kind_of(path):
    """'movie' (.mp4), 'still' (.png), 'frames' (a folder) or 'html' (a web twin); UsageError for
    another suffix."""
    suffix = path.suffix.lower()
    kinds = {"": "frames", ".mp4": "movie", ".png": "still", ".html": "html"}
    if suffix not in kinds:
        raise UsageError(f"--out {path}: expected a .mp4, .png or .html file, or a folder")
    return kinds[suffix]


def check_writable(path):
    """UsageError unless ``path`` (a file or a folder to create) can be written."""
    folder = path if not path.suffix else path.parent
    existing = folder
    while not existing.exists():
        existing = existing.parent
    try:
        if not existing.is_dir():
            raise OSError(f"{existing} is not a folder")
        with tempfile.TemporaryFile(dir=existing):  # access() says yes to root even on /proc
            pass
    except OSError as error:
        raise UsageError(f"cannot write {path}: {error}") from None
    if path.suffix and path.is_dir():
        raise UsageError(f"cannot write {path}: it is a folder")


def check_replaceable_folder(folder):
    """UsageError unless ``folder`` is missing or holds numbered frames only: a whole run replaces it."""
    if not folder.is_dir():
        return
    others = sorted(name for name in os.listdir(folder) if not FRAME_NAME.fullmatch(name))
    if others:
        raise UsageError(
            f"--out {folder}: a whole run replaces the folder, which holds {len(others)} other "
            f"files such as {others[0]!r}: give a new folder, one of frames, or --frames A:B"
        )


def render_size(scene):
    render = scene.render
    return tuple(
        round(side * render.resolution_percentage / 100) for side in (render.resolution_x, render.resolution_y)
    )


@contextlib.contextmanager
def quiet(verbose):
    """Blender's own log lines (a line a frame written, the GPU's warnings) kept out of the
    terminal unless ``verbose``: file descriptors 1 and 2 go to a scratch file for the block,
    while Python's own output (progress, errors) still reaches the terminal."""
    if verbose:
        yield
        return
    sys.stdout.flush()
    sys.stderr.flush()
    saved = {fd: os.dup(fd) for fd in (1, 2)}
    streams = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = (_onto(stream, saved) for stream in streams)
    with tempfile.TemporaryFile() as log:
        for fd in saved:
            os.dup2(log.fileno(), fd)
        try:
            yield
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            for fd, copy in saved.items():
                os.dup2(copy, fd)
                os.close(copy)
            for stream, original in zip((sys.stdout, sys.stderr), streams):
                if stream is not original:
                    stream.close()
            sys.stdout, sys.stderr = streams


def _onto(stream, saved):
    """A Python stream writing to the file descriptor 1 or 2 moved onto its saved copy; any
    other stream (a test's capture) as it is."""
    try:
        fd = stream.fileno()
    except (AttributeError, OSError, ValueError):
        return stream
    return os.fdopen(os.dup(saved[fd]), "w", buffering=1) if fd in saved else stream


def render_still(scene, frame, out, verbose=False):
    """Render ``frame`` to the PNG ``out``; returns [out]."""
    _still_settings(scene)
    scene.frame_set(frame)
    with safe_write.writing(out) as partial, quiet(verbose):
        progress = Progress(1, stream=sys.stdout)
        _render_to(scene, partial)
        progress.frame_done()
        progress.finish()
        safe_write.check_png(partial, render_size(scene))
        safe_write.replace(partial, out)
    return [out]


def _still_settings(scene):
    image = scene.render.image_settings
    if hasattr(image, "media_type"):  # Blender 5.0 and newer
        image.media_type = "IMAGE"
    image.file_format = "PNG"
    image.color_mode, image.compression = "RGB", 90  # frames for documents and movies: small,
    scene.render.dither_intensity = 0.0  # and without dithering noise, which PNG cannot compress


def _render_to(scene, path):
    scene.render.filepath = os.path.abspath(path)
    bpy.ops.render.render(write_still=True)


def frame_signature(scene):
    """A digest of what a render of the current frame depends on that changes from frame to frame:
    every object's transform and visibility, the driven meshes' and curves' points and the
    texts' characters. Two frames with the same signature render the same image."""
    digest = hashlib.blake2b(digest_size=16)
    for obj in scene.objects:
        digest.update(obj.name.encode())
        digest.update(bytes([obj.hide_render]))
        digest.update(np.array(obj.matrix_world, dtype=np.float32).tobytes())
        if obj.qd.role in SHAPED_ROLES:
            digest.update(_points(obj).tobytes())
        text = obj.get("qd_text")
        if text is not None:
            digest.update(text.encode())
    return digest.digest()


def _points(obj):
    if obj.type == "MESH":
        points = np.empty(3 * len(obj.data.vertices), dtype=np.float32)
        obj.data.attributes["position"].data.foreach_get("vector", points)
        return points
    points = np.empty(4 * len(obj.data.splines[0].points), dtype=np.float32)
    obj.data.splines[0].points.foreach_get("co", points)
    return points


def distinct_frames(scene, frames):
    """Which of ``frames`` (in order) render differently from the frame before (the first does)."""
    signatures = []
    for frame in frames:
        scene.frame_set(frame)
        signatures.append(frame_signature(scene))
    return [n == 0 or signatures[n] != signatures[n - 1] for n in range(len(frames))]


def render_animation(scene, start, end, out, kind, whole=True, verbose=False, chapters=None, audio=None):
    """Render frames ``start`` to ``end`` as a movie or a folder of frames; the paths written.
    A folder is replaced as a whole, or with ``whole`` False (a chunk) only the chunk's frames.
    A frame that renders like the one before it (a hold) is not rendered again but linked.
    ``chapters``: [(seconds, title)] for the movie's metadata; ``audio``: a recording (a path) for
    the movie's sound, from its first frame."""
    frames = list(range(start, end + 1))
    new = distinct_frames(scene, frames)
    _still_settings(scene)
    with safe_write.writing(out) as partial, quiet(verbose):
        if kind == "movie":
            stills = safe_write.temporary(out.with_suffix(""))
            try:
                _render_frames_to(scene, frames, new, stills)
                encode(stills, frames, partial, scene.render.fps / scene.render.fps_base, chapters, audio)
            finally:
                safe_write.discard(stills)
            check_movie(partial, len(frames), render_size(scene))
            if audio is not None:
                check_sound(partial)
            safe_write.replace(partial, out)
            return [out]
        names = _render_frames_to(scene, frames, new, partial)
        for name in names:
            try:
                safe_write.check_png(partial / name, render_size(scene))
            except (safe_write.Damaged, OSError) as error:
                raise safe_write.Damaged(f"{name}: {getattr(error, 'strerror', None) or error}") from None
        if whole:
            safe_write.replace(partial, out)
        else:
            safe_write.replace_each(partial, names, out)
        return [out / name for name in names]


def _render_frames_to(scene, frames, new, folder):
    """Render the new frames into ``folder`` as frame_NNNN.png, linking each repeated frame to
    the one before it; the names, in order. Under Workbench's FXAA, a frame shown once (in
    motion) is rendered without anti-aliasing, which halves its time; a held frame keeps FXAA."""
    folder.mkdir()
    progress = Progress(len(frames), weights=[1.0 if fresh else 0.0 for fresh in new], stream=sys.stdout)
    names = [f"frame_{frame:04d}.png" for frame in frames]
    smoothing = scene.display.render_aa
    fxaa = scene.render.engine == "BLENDER_WORKBENCH" and smoothing == "FXAA"
    held = [n + 1 < len(frames) and not new[n + 1] for n in range(len(frames))]
    try:
        for n, (frame, fresh) in enumerate(zip(frames, new)):
            if fresh:
                scene.frame_set(frame)
                scene.display.render_aa = "OFF" if fxaa and not held[n] else smoothing
                _render_to(scene, folder / names[n])
            else:
                os.link(folder / names[n - 1], folder / names[n])
            progress.frame_done()
    finally:
        scene.display.render_aa = smoothing
    progress.finish()
    return names


def encode(folder, frames, out, fps, chapters=None, audio=None):
    """H.264 from the numbered frames in ``folder``: with the ffmpeg of imageio-ffmpeg where it is
    installed (fast; with chapter marks), else through Blender's own sequencer; with ``audio``
    (a recording's path) as its AAC sound."""
    try:
        import imageio_ffmpeg
    except ImportError:  # a Blender of its own, without the pipeline's Python packages
        return _encode_in_blender(folder, frames, out, fps, audio)
    command = [
        imageio_ffmpeg.get_ffmpeg_exe(),
        "-nostdin",
        "-y",
        "-loglevel",
        "error",
        "-framerate",
        f"{fps:g}",
        "-start_number",
        str(frames[0]),
        "-i",
        str(folder / "frame_%04d.png"),
    ]
    if chapters:
        metadata = folder / "chapters.txt"
        metadata.write_text(captions.ffmetadata(chapters, len(frames) / fps), encoding="utf-8")
        command += ["-f", "ffmetadata", "-i", str(metadata), "-map", "0", "-map_metadata", "1", "-map_chapters", "1"]
    command += [
        "-c:v",
        "libx264",
        "-pix_fmt",
        "yuv420p",
        "-crf",
        "18",
        "-preset",
        "medium",
        "-movflags",
        "+faststart",
        "-f",
        "mp4",
        str(out),
    ]
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        raise safe_write.Damaged(f"ffmpeg could not encode the movie: {' '.join(result.stderr.split())[-300:]}")
    if audio is not None:
        mux_audio(imageio_ffmpeg.get_ffmpeg_exe(), out, audio)
    return None


AUDIO_SUFFIXES = (".wav", ".mp3", ".m4a", ".ogg")


def audio_seconds(path):
    """How long the recording at ``path`` lasts, in seconds (read by Blender's audio library);
    UsageError naming it if it is not a recording qd takes or does not read."""
    import aud

    if path.suffix.lower() not in AUDIO_SUFFIXES:
        raise UsageError(f"--audio {path}: expected a {', '.join(AUDIO_SUFFIXES)} recording")
    try:
        sound = aud.Sound(str(path))
        rate = sound.specs[0]
        samples = sound.length
    except aud.error as error:
        raise UsageError(f"--audio {path}: cannot read it as a recording ({error})") from None
    if not (rate > 0 and samples > 0):
        raise UsageError(f"--audio {path}: the recording is empty")
    return samples / rate


def mux_audio(ffmpeg, movie, audio):
    """Give ``movie`` (an H.264 .mp4, its chapters kept) the recording ``audio`` as AAC sound,
    in place: written beside it under a temporary name, then renamed over it."""
    muxed = safe_write.temporary(movie)
    try:
        command = [ffmpeg, "-nostdin", "-y", "-loglevel", "error", "-i", str(movie), "-i", str(audio)]
        command += ["-map", "0:v", "-map", "1:a", "-map_chapters", "0", "-c:v", "copy", "-c:a", "aac", "-b:a", "160k"]
        command += ["-movflags", "+faststart", "-f", "mp4", str(muxed)]
        result = subprocess.run(command, capture_output=True, text=True)
        if result.returncode != 0:
            raise safe_write.Damaged(f"ffmpeg could not add the audio: {' '.join(result.stderr.split())[-300:]}")
        os.replace(muxed, movie)
    finally:
        safe_write.discard(muxed)


def check_sound(path):
    """safe_write.Damaged unless Blender's audio library reads a sound track from the movie ``path``."""
    import aud

    try:
        length = aud.Sound(str(path)).length
    except aud.error:
        raise safe_write.Damaged("the movie has no sound track that decodes") from None
    if length <= 0:
        raise safe_write.Damaged("the movie's sound track is empty")


def _add_sound_strip(editor, audio):
    """The recording ``audio`` as a sound strip from the encoder scene's first frame."""
    strips = editor.strips if hasattr(editor, "strips") else editor.sequences  # renamed in Blender 5.0
    strips.new_sound("QD Sound", str(audio), 2, 1)


def _sound_settings(scene):
    ffmpeg = scene.render.ffmpeg
    ffmpeg.audio_codec, ffmpeg.audio_channels, ffmpeg.audio_bitrate = "AAC", "STEREO", 160


def _encode_in_blender(folder, frames, out, fps, audio=None):
    names = [f"frame_{frame:04d}.png" for frame in frames]
    size = render_size(bpy.context.scene)
    encoder = bpy.data.scenes.new("QD Encoder")
    try:
        encoder.render.resolution_x, encoder.render.resolution_y = size
        encoder.render.resolution_percentage = 100
        encoder.render.fps, encoder.render.fps_base = round(fps * 1000), 1000.0
        editor = encoder.sequence_editor_create()
        strips = editor.strips if hasattr(editor, "strips") else editor.sequences  # renamed in Blender 5.0
        strip = strips.new_image("QD Frames", str(folder / names[0]), 1, 1)
        for name in names[1:]:
            strip.elements.append(name)
        encoder.frame_start, encoder.frame_end = 1, len(names)
        _movie_settings(encoder)
        if audio is not None:
            _add_sound_strip(editor, audio)
            _sound_settings(encoder)
        encoder.render.filepath = os.path.abspath(out)
        bpy.ops.render.render(animation=True, scene=encoder.name)
    finally:
        bpy.data.scenes.remove(encoder)


def _movie_settings(scene):
    image = scene.render.image_settings
    if hasattr(image, "media_type"):  # Blender 5.0 and newer
        image.media_type = "VIDEO"
    image.file_format = "FFMPEG"
    ffmpeg = scene.render.ffmpeg
    ffmpeg.format, ffmpeg.codec = "MPEG4", "H264"
    ffmpeg.constant_rate_factor = "HIGH"
    ffmpeg.ffmpeg_preset = "GOOD"


def write_subtitles(movie, cues):
    """The captions beside ``movie`` as WebVTT (x.vtt) and SRT (x.srt), the same cues and timing;
    each read back before it replaces anything. The paths."""
    written = []
    for suffix, writer in ((".vtt", captions.webvtt), (".srt", captions.srt)):
        final = movie.with_suffix(suffix)
        with safe_write.writing(final) as partial:
            partial.write_text(writer(cues), encoding="utf-8")
            try:
                read_back = captions.parse_subtitles(partial.read_text(encoding="utf-8"))
            except ValueError as error:
                raise safe_write.Damaged(str(error)) from None
            if read_back != list(cues):
                raise safe_write.Damaged("the subtitles do not read back as written")
            safe_write.replace(partial, final)
        written.append(final)
    return written


def check_movie(path, count, size):
    """safe_write.Damaged unless Blender's movie reader decodes ``count`` frames of ``size`` from ``path``."""
    try:
        clip = bpy.data.movieclips.load(str(path))
    except RuntimeError:
        raise safe_write.Damaged("the movie does not decode") from None
    try:
        found = clip.frame_duration, tuple(clip.size)
    finally:
        bpy.data.movieclips.remove(clip)
    if found != (count, tuple(size)):
        raise safe_write.Damaged(
            f"the movie decodes to {found[0]} frames of {found[1][0]}x{found[1][1]}, "
            f"expected {count} of {size[0]}x{size[1]}"
        )


def save_baked(scene, path):
    """Bake the scene for stock Blender and save it (a temporary file, checked and renamed)."""
    bake_scene(scene)
    scene.render.filepath = "//frames/frame_####"  # beside the .blend, for blender -b scene.blend -a
    image = scene.render.image_settings
    if hasattr(image, "media_type"):  # Blender 5.0 and newer
        image.media_type = "IMAGE"
    image.file_format = "PNG"
    with safe_write.writing(path) as partial:
        bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(partial), copy=True, compress=True)
        check_blend(partial, scene.name)
        safe_write.replace(partial, path)
    return path


def check_blend(path, scene_name):
    """safe_write.Damaged unless ``path`` is a whole .blend whose scenes Blender's reader lists."""
    safe_write.check_blend_structure(path)
    try:
        with bpy.data.libraries.load(str(path)) as (found, _):
            scenes = list(found.scenes)
    except (OSError, RuntimeError) as error:
        raise safe_write.Damaged(f"Blender cannot read the .blend: {error}") from None
    if scene_name not in scenes:
        raise safe_write.Damaged(f"the .blend holds the scenes {scenes}, not {scene_name!r}")
