"""The look and the cost of each engine: the WCAG contrast of the tag and of the text, and the
seconds a frame.

Run: .venv/bin/python -m benchmarks.bench_look [--engines workbench,cycles,eevee] [--skip-times]
Contrast (targets 3:1 for the tag, 4.5:1 for the text; ``qd_addon/pipeline/contrast.py`` says
how the pixels are picked): the tag's median on fig1, hold-k at frame 130 and at the belt trick's
middle, the text's cores (90th percentile) on fig1 and hold-k, at 640x360 and SAMPLES (8
anti-aliasing passes in Workbench, 4 samples in Cycles and EEVEE). The suite measures Workbench
with FXAA, Cycles so, and EEVEE's tag on one frame at 160x90 and one sample; this measures EEVEE
everywhere. Times: the hold-k scene at each quality (preview: half the asked size
and fewer samples) asked for 640x360 and 1280x720, two frames: the first (a still's cost, with
the shaders and the scene's acceleration built) and the next (a frame of a movie).
"""

import argparse
import tempfile
import time
from pathlib import Path

import bpy
import numpy as np

from qd_addon.blender import lookup
from qd_addon.pipeline import contrast, presets, readout_glyphs, scene

SAMPLES = {"workbench": 8, "cycles": 4, "eevee": 4}
TAG_FRAMES = {"fig1": "best", "hold-k": 130, "hold-k trick": "middle"}
TEXT_FRAMES = ("fig1", "hold-k")


def animated(program, engine, resolution, **options):
    name = program.split()[0]
    built, preset, found = scene.build_scene(
        scene.SceneOptions(program=name, engine=engine, resolution=resolution, **options)
    )
    frame = TAG_FRAMES[program]
    built.frame_set(presets.key_frames(built, found, preset)[frame] if isinstance(frame, str) else frame)
    return built, found


def measure_contrast(engine, folder):
    for program in TAG_FRAMES:
        built, found = animated(program, engine, (640, 360), samples=SAMPLES[engine])
        ratios = contrast.object_contrasts(built, [lookup.tag_of(belt) for belt in found.belts], folder)
        print(f"{engine:9s} tag  {program:13s} median {np.median(ratios):5.2f}:1 over {ratios.size} pixels")
    for program in TEXT_FRAMES:
        built, _ = animated(program, engine, (640, 360), samples=SAMPLES[engine])
        texts = [obj for obj in built.objects if "qd_caption" in obj] + [
            obj for obj, _ in readout_glyphs.readouts(built)
        ]
        ratios = contrast.object_contrasts(built, texts, folder)
        print(f"{engine:9s} text {program:13s} cores  {np.percentile(ratios, 90):5.2f}:1 over {ratios.size} pixels")


def render_seconds(built, path):
    built.render.filepath = str(path)
    started = time.perf_counter()
    bpy.ops.render.render(write_still=True)
    return time.perf_counter() - started


def measure_times(engine, folder):
    for quality in scene.QUALITIES:
        for asked in ((640, 360), (1280, 720)):
            built, _ = animated("hold-k", engine, asked, quality=quality)
            first = render_seconds(built, Path(folder) / "first.png")
            built.frame_set(built.frame_current + 1)
            second = render_seconds(built, Path(folder) / "second.png")
            width, height = built.render.resolution_x, built.render.resolution_y
            samples = {"cycles": built.cycles.samples, "eevee": built.eevee.taa_render_samples}.get(engine, "-")
            print(
                f"{engine:9s} {quality:7s} {width}x{height} samples {samples}: first frame {first:6.1f} s, "
                f"next {second:6.1f} s",
                flush=True,
            )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--engines", default="workbench,cycles,eevee")
    parser.add_argument("--skip-times", action="store_true")
    args = parser.parse_args()
    scene.ensure_registered()
    with tempfile.TemporaryDirectory() as folder:
        for engine in args.engines.split(","):
            measure_contrast(engine, folder)
            if not args.skip_times:
                measure_times(engine, folder)


if __name__ == "__main__":
    main()
