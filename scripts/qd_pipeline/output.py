"""Writing what --out asks for: an H.264 movie, one still, or a folder of numbered PNG frames,
and the farm-ready .blend. This is the one place where outputs are written: each is rendered
under a temporary name beside its final one, checked (a movie decoded by Blender's reader for
its frame count and size, PNGs read back whole, a .blend's structure and scenes), and only then
renamed over the previous output (see ``staging``); a failure keeps the previous output."""

import os
import re
import tempfile
import time

import bpy

from . import staging
from .bake import bake_scene
from .cli import UsageError

FRAME_NAME = re.compile(r"frame_\d{4,}\.png")


def kind_of(path):
    """'movie' (.mp4), 'still' (.png) or 'frames' (a folder); UsageError for another suffix."""
    suffix = path.suffix.lower()
    kinds = {"": "frames", ".mp4": "movie", ".png": "still"}
    if suffix not in kinds:
        raise UsageError(f"--out {path}: expected a .mp4 or .png file, or a folder")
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


class Progress:
    """One line per frame: frame n of N, elapsed time and an estimate of the time left."""

    def __init__(self, total):
        self.total, self.done = total, 0
        self.start = time.monotonic()

    def frame_done(self, frame):
        self.done += 1
        elapsed = time.monotonic() - self.start
        left = elapsed / self.done * (self.total - self.done)
        print(f"frame {frame} ({self.done} of {self.total})  elapsed {elapsed:6.1f}s  left {left:6.1f}s",
              flush=True)


def check_replaceable_folder(folder):
    """UsageError unless ``folder`` is missing or holds numbered frames only: a whole run replaces it."""
    if not folder.is_dir():
        return
    others = sorted(name for name in os.listdir(folder) if not FRAME_NAME.fullmatch(name))
    if others:
        raise UsageError(f"--out {folder}: a whole run replaces the folder, which holds {len(others)} other "
                         f"files such as {others[0]!r}: give a new folder, one of frames, or --frames A:B")


def render_size(scene):
    render = scene.render
    return tuple(round(side * render.resolution_percentage / 100) for side in
                 (render.resolution_x, render.resolution_y))


def render_still(scene, frame, out):
    """Render ``frame`` to the PNG ``out``; returns [out]."""
    image = scene.render.image_settings
    image.file_format = "PNG"
    image.color_mode, image.compression = "RGB", 100  # stills are for documents: keep them small,
    scene.render.dither_intensity = 0.0  # and without dithering noise, which PNG cannot compress
    scene.frame_set(frame)
    progress = Progress(1)
    with staging.writing(out) as partial:
        scene.render.filepath = os.path.abspath(partial)
        bpy.ops.render.render(write_still=True)
        progress.frame_done(frame)
        staging.check_png(partial, render_size(scene))
        staging.replace(partial, out)
    return [out]


def render_animation(scene, start, end, out, kind, whole=True):
    """Render frames ``start`` to ``end`` as a movie or a folder of frames; the paths written.
    A folder is replaced as a whole, or with ``whole`` False (a chunk) only the chunk's frames."""
    frames = scene.frame_start, scene.frame_end
    scene.frame_start, scene.frame_end = start, end
    progress = Progress(end - start + 1)
    handler = lambda scene_, *_: progress.frame_done(scene_.frame_current)  # noqa: E731
    bpy.app.handlers.render_write.append(handler)
    try:
        with staging.writing(out) as partial:
            if kind == "movie":
                return [_render_movie(scene, partial, end - start + 1, out)]
            return _render_frames(scene, partial, range(start, end + 1), out, whole)
    finally:
        bpy.app.handlers.render_write.remove(handler)
        scene.frame_start, scene.frame_end = frames


def _render_movie(scene, partial, count, out):
    image = scene.render.image_settings
    if hasattr(image, "media_type"):  # Blender 5.0 and newer
        image.media_type = "VIDEO"
    image.file_format = "FFMPEG"
    ffmpeg = scene.render.ffmpeg
    ffmpeg.format, ffmpeg.codec = "MPEG4", "H264"
    ffmpeg.constant_rate_factor = "HIGH"
    ffmpeg.ffmpeg_preset = "GOOD"
    scene.render.filepath = os.path.abspath(partial)
    bpy.ops.render.render(animation=True)
    check_movie(partial, count, render_size(scene))
    staging.replace(partial, out)
    return out


def check_movie(path, count, size):
    """staging.Damaged unless Blender's movie reader decodes ``count`` frames of ``size`` from ``path``."""
    try:
        clip = bpy.data.movieclips.load(str(path))
    except RuntimeError:
        raise staging.Damaged("the movie does not decode") from None
    try:
        found = clip.frame_duration, tuple(clip.size)
    finally:
        bpy.data.movieclips.remove(clip)
    if found != (count, tuple(size)):
        raise staging.Damaged(f"the movie decodes to {found[0]} frames of {found[1][0]}x{found[1][1]}, "
                              f"expected {count} of {size[0]}x{size[1]}")


def _render_frames(scene, partial, frames, folder, whole):
    scene.render.image_settings.file_format = "PNG"
    partial.mkdir()
    scene.render.filepath = os.path.join(os.path.abspath(partial), "frame_####")
    bpy.ops.render.render(animation=True)
    names = [f"frame_{frame:04d}.png" for frame in frames]
    for name in names:
        try:
            staging.check_png(partial / name, render_size(scene))
        except (staging.Damaged, OSError) as error:
            raise staging.Damaged(f"{name}: {getattr(error, 'strerror', None) or error}") from None
    if whole:
        staging.replace(partial, folder)
    else:
        staging.replace_each(partial, names, folder)
    return [folder / name for name in names]


def save_baked(scene, path):
    """Bake the scene for stock Blender and save it (a temporary file, checked and renamed)."""
    bake_scene(scene)
    scene.render.filepath = "//frames/frame_####"  # beside the .blend, for blender -b scene.blend -a
    image = scene.render.image_settings
    if hasattr(image, "media_type"):  # Blender 5.0 and newer
        image.media_type = "IMAGE"
    image.file_format = "PNG"
    with staging.writing(path) as partial:
        bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(partial), copy=True, compress=True)
        check_blend(partial, scene.name)
        staging.replace(partial, path)
    return path


def check_blend(path, scene_name):
    """staging.Damaged unless ``path`` is a whole .blend whose scenes Blender's reader lists."""
    staging.check_blend_structure(path)
    try:
        with bpy.data.libraries.load(str(path)) as (found, _):
            scenes = list(found.scenes)
    except (OSError, RuntimeError) as error:
        raise staging.Damaged(f"Blender cannot read the .blend: {error}") from None
    if scene_name not in scenes:
        raise staging.Damaged(f"the .blend holds the scenes {scenes}, not {scene_name!r}")
