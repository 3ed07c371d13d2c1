"""Render quaternion demonstrator movies and stills: the paper's figures, programs, the tour.

    blender -b -P scripts/render_movie.py -- [options]     (a Blender 4.2 or newer)
    python scripts/render_movie.py [options]               (the bpy module)

Builds a demonstrator scene, keys a program (or a preset), and renders it with Cycles,
EEVEE or Workbench: an H.264 movie (--out x.mp4), one still (--out x.png) or numbered PNG
frames (--out a folder). --save-blend writes a baked .blend that stock Blender renders with
no add-on (for render farms); --frames A:B renders a chunk of the frames.
Bad input prints one line naming it and exits with status 2.
"""

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from scripts.qd_pipeline.cli import Parser, UsageError, resolution, script_arguments  # noqa: E402

# quality: (resolution scale, samples for each engine; for Workbench the anti-aliasing samples,
# where 2 is FXAA: at 1280x720 on a 2-core CPU a frame takes 0.5 s with FXAA, 1 s with 5 samples)
QUALITIES = {
    "preview": (0.5, {"cycles": 16, "eevee": 16, "workbench": 2}),
    "final": (1.0, {"cycles": 64, "eevee": 64, "workbench": 2}),
}
DEFAULTS = {"program": "default", "engine": "workbench", "resolution": "1280x720", "fps": 30,
            "quality": "final", "out": "renders/qd.mp4"}


def parse_arguments(argv):
    from scripts.qd_pipeline.presets import PRESETS

    parser = Parser(prog="render_movie.py", description=__doc__.splitlines()[0],
                     formatter_class=argparse.RawDescriptionHelpFormatter,
                     epilog="presets: " + "; ".join(f"{p.name}: {p.description}" for p in PRESETS.values()))
    parser.add_argument("--program", default=DEFAULTS["program"],
                        help="a preset name or tokens such as 'i j -k' (i, j, k, -i, -j, -k, reset); "
                             "default: the tour")
    parser.add_argument("--engine", choices=("cycles", "eevee", "workbench"), default=DEFAULTS["engine"],
                        help="render engine (default workbench: fast on a CPU)")
    parser.add_argument("--resolution", default=DEFAULTS["resolution"], help="WxH (default 1280x720)")
    parser.add_argument("--fps", type=int, default=DEFAULTS["fps"], help="frames per second (default 30)")
    parser.add_argument("--samples", type=int, help="render samples (default: set by --quality)")
    parser.add_argument("--quality", choices=tuple(QUALITIES), default=DEFAULTS["quality"],
                        help="preview renders at half resolution with fewer samples")
    parser.add_argument("--frames", help="A:B, render only frames A to B of the animation (a chunk)")
    parser.add_argument("--out", default=DEFAULTS["out"],
                        help="x.mp4 (H.264 movie), x.png (one still) or a folder (numbered PNG frames)")
    parser.add_argument("--save-blend", type=Path, help="also save the scene, baked for stock Blender")
    parser.add_argument("--axes", action=argparse.BooleanOptionalAction, default=True,
                        help="show the i, j, k axes (default: shown; --no-axes hides them)")
    parser.add_argument("--still-frame", help="with a .png --out: a frame number, or start, middle, end or "
                                              "best (default: best, the preset's most telling frame)")
    args = parser.parse_args(argv)
    args.resolution = resolution(args.resolution)
    if args.fps < 1 or args.fps > 240:
        raise UsageError(f"--fps must be between 1 and 240, got {args.fps}")
    if args.samples is not None and args.samples < 1:
        raise UsageError(f"--samples must be positive, got {args.samples}")
    args.out = Path(args.out)
    args.kind = "movie" if args.out.suffix.lower() == ".mp4" else "still" if args.out.suffix.lower() == ".png" \
        else "frames"
    if args.out.suffix and args.kind == "frames":
        raise UsageError(f"--out {args.out}: expected a .mp4 or .png file, or a folder")
    return args


def parse_frames(text, first, last):
    """The chunk A:B as a (start, end) pair within first..last; UsageError otherwise."""
    if text is None:
        return first, last
    try:
        start, end = (int(part) for part in text.split(":"))
    except ValueError:
        raise UsageError(f"--frames must be A:B such as 1:48, got {text!r}") from None
    if not first <= start <= end <= last:
        raise UsageError(f"--frames {text}: the animation has frames {first} to {last}; need {first} <= A <= B "
                         f"<= {last}")
    return start, end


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


def ensure_addon():
    """The add-on's operators: the installed extension if enabled, else this repository's copy."""
    import bpy

    if not hasattr(bpy.types.Object, "qd"):
        import qd_addon

        qd_addon.register()


def build_scene(args):
    """A fresh scene with the preset's demonstrators, keyed; returns (scene, preset, belts)."""
    import bpy

    from qd_addon.build import material
    from scripts.qd_pipeline import presets, readout, stage

    preset = presets.preset_for(args.program)
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    scene.frame_start = scene.frame_end = 1
    belts = preset.build(scene)
    scene.frame_end += presets.HOLD
    camera = stage.add_camera(scene, preset.look)
    stage.add_lights_and_world(scene, floor=args.engine != "workbench")
    scale, samples = QUALITIES[args.quality]
    size = [max(16, round(side * scale)) for side in args.resolution]
    if args.kind == "movie":  # H.264 needs even sizes
        size = [side - side % 2 for side in size]
    stage.configure_engine(scene, args.engine, args.samples or samples[args.engine], tuple(size), args.fps)
    bpy.context.view_layer.update()
    scene.render.use_stamp = False  # the movies show the readout in the scene instead
    if not args.axes:
        for belt in belts:
            belt.qd.show_axes = False
    text_material = material("QD Readout", (0.05, 0.05, 0.05, 1.0), roughness=0.6)
    for belt in belts:
        if len(belts) == 1:
            display = readout.attach(belt, scene, text_material)
            stage.pin_to_view(display, scene, camera, 0.04, 0.16, 0.045)
        else:  # q alone, centred under each demonstrator
            display = readout.attach(belt, scene, text_material, lines=1)
            x = stage.frame_position(scene, camera, belt.parent.matrix_world.translation)[0]
            stage.pin_to_view(display, scene, camera, x, 0.2, 0.028, shift=-0.5 * readout.advance() * 37)
    if preset.caption:
        stage.caption(scene, camera, preset.caption)
    scene.frame_set(1)
    return scene, preset, belts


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


def render(scene, args, preset):
    """Render what --out asks for, through temporary names renamed at the end."""
    import bpy

    from scripts.qd_pipeline import presets

    start, end = parse_frames(args.frames, scene.frame_start, scene.frame_end)
    image = scene.render.image_settings
    args.out.parent.mkdir(parents=True, exist_ok=True)
    if args.kind == "still":
        frame = _still_frame(args.still_frame or "best", presets.key_frames(scene, preset), start, end)
        image.file_format = "PNG"
        image.color_mode, image.compression = "RGB", 100  # stills are for documents: keep them small,
        scene.render.dither_intensity = 0.0  # and without dithering noise, which PNG cannot compress
        partial = args.out.with_name(f".{args.out.stem}.partial.png")
        scene.frame_set(frame)
        scene.render.filepath = str(partial)
        progress = Progress(1)
        bpy.ops.render.render(write_still=True)
        progress.frame_done(frame)
        os.replace(partial, args.out)
        return [args.out]
    whole = scene.frame_start, scene.frame_end
    scene.frame_start, scene.frame_end = start, end
    progress = Progress(end - start + 1)
    handler = lambda scene_, *_: progress.frame_done(scene_.frame_current)  # noqa: E731
    bpy.app.handlers.render_write.append(handler)
    try:
        if args.kind == "movie":
            return [_render_movie(scene, args.out)]
        return _render_frames(scene, args.out)
    finally:
        bpy.app.handlers.render_write.remove(handler)
        scene.frame_start, scene.frame_end = whole


def _still_frame(choice, key_frames, start, end):
    if choice in key_frames:
        return min(max(key_frames[choice], start), end)
    try:
        frame = int(choice)
    except ValueError:
        raise UsageError(f"--still-frame must be a frame number or start, middle, end, best; got {choice!r}") \
            from None
    if not start <= frame <= end:
        raise UsageError(f"--still-frame {frame} is outside the frames {start} to {end}")
    return frame


def _render_movie(scene, out):
    import bpy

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
    import bpy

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
    import bpy

    from scripts.qd_pipeline.bake import bake_scene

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


def main(argv):
    started = time.monotonic()
    try:
        args = parse_arguments(argv)
        check_writable(args.out)
        if args.save_blend:
            if args.save_blend.suffix != ".blend":
                raise UsageError(f"--save-blend {args.save_blend}: expected a .blend path")
            check_writable(args.save_blend)
        ensure_addon()
        try:
            scene, preset, _ = build_scene(args)
        except ValueError as error:
            raise UsageError(str(error)) from None
        parse_frames(args.frames, scene.frame_start, scene.frame_end)
        written = render(scene, args, preset)
        if args.save_blend:
            written.append(save_baked(scene, args.save_blend))
    except UsageError as error:
        print(f"render_movie.py: error: {error}", file=sys.stderr)
        return 2
    except Exception as error:  # noqa: BLE001 - under blender -b -P an escaping error would exit 0
        print(f"render_movie.py: failed: {type(error).__name__}: {error}", file=sys.stderr)
        return 1
    names = written if len(written) <= 3 else [f"{len(written)} frames in {args.out}"]
    print(f"wrote {', '.join(map(str, names))} in {time.monotonic() - started:.1f}s")
    return 0


def exit_with(status):
    """Exit with ``status``. The bpy 4.2 module segfaults in the interpreter's teardown once the
    add-on is registered (see tests/conftest.py), which would replace the status: skip it there."""
    sys.stdout.flush()
    sys.stderr.flush()
    bpy = sys.modules.get("bpy")
    if bpy is not None and bpy.app.version < (4, 3, 0) and not bpy.app.binary_path:
        os._exit(status)
    sys.exit(status)


if __name__ == "__main__":
    exit_with(main(script_arguments()))
