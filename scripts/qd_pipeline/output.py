"""Writing what --out asks for: an H.264 movie, one still, or a folder of numbered PNG frames,
and the farm-ready .blend. Each is written under a temporary name and renamed when complete."""

import os
import tempfile
import time

import bpy

from .bake import bake_scene
from .cli import UsageError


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


def render_still(scene, frame, out):
    """Render ``frame`` to the PNG ``out``; returns [out]."""
    image = scene.render.image_settings
    image.file_format = "PNG"
    image.color_mode, image.compression = "RGB", 100  # stills are for documents: keep them small,
    scene.render.dither_intensity = 0.0  # and without dithering noise, which PNG cannot compress
    out.parent.mkdir(parents=True, exist_ok=True)
    partial = out.with_name(f".{out.stem}.partial.png")
    scene.frame_set(frame)
    scene.render.filepath = str(partial)
    progress = Progress(1)
    bpy.ops.render.render(write_still=True)
    progress.frame_done(frame)
    os.replace(partial, out)
    return [out]


def render_animation(scene, start, end, out, kind):
    """Render frames ``start`` to ``end`` as a movie or a folder of frames; the paths written."""
    whole = scene.frame_start, scene.frame_end
    scene.frame_start, scene.frame_end = start, end
    progress = Progress(end - start + 1)
    handler = lambda scene_, *_: progress.frame_done(scene_.frame_current)  # noqa: E731
    bpy.app.handlers.render_write.append(handler)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        if kind == "movie":
            return [_render_movie(scene, out)]
        return _render_frames(scene, out)
    finally:
        bpy.app.handlers.render_write.remove(handler)
        scene.frame_start, scene.frame_end = whole


def _render_movie(scene, out):
    image = scene.render.image_settings
    if hasattr(image, "media_type"):  # Blender 5.0 and newer
        image.media_type = "VIDEO"
    image.file_format = "FFMPEG"
    ffmpeg = scene.render.ffmpeg
    ffmpeg.format, ffmpeg.codec = "MPEG4", "H264"
    ffmpeg.constant_rate_factor = "HIGH"
    ffmpeg.ffmpeg_preset = "GOOD"
    partial = out.with_name(f".{out.stem}.partial.mp4")
    scene.render.filepath = str(partial)
    bpy.ops.render.render(animation=True)
    os.replace(partial, out)
    return out


def _render_frames(scene, folder):
    scene.render.image_settings.file_format = "PNG"
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=folder, prefix=".partial-") as partial:
        scene.render.filepath = os.path.join(partial, "frame_####")
        bpy.ops.render.render(animation=True)
        written = []
        for name in sorted(os.listdir(partial)):
            os.replace(os.path.join(partial, name), folder / name)
            written.append(folder / name)
    return written


def save_baked(scene, path):
    """Bake the scene for stock Blender and save it (a temporary file renamed at the end)."""
    bake_scene(scene)
    scene.render.filepath = "//frames/frame_####"  # beside the .blend, for blender -b scene.blend -a
    image = scene.render.image_settings
    if hasattr(image, "media_type"):  # Blender 5.0 and newer
        image.media_type = "IMAGE"
    image.file_format = "PNG"
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(f".{path.stem}.partial.blend")
    bpy.ops.wm.save_as_mainfile(filepath=str(partial), copy=True, compress=True)
    os.replace(partial, path)
    return path
