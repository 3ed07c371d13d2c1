"""The web twin of a program (default: the tour): its size, the morph targets kept, the time to
write it, and the page's load time in headless Chromium (SwiftShader), from navigation until
the animation is ready; with --plain, the plain export of the baked scene beside it (one shape
key a frame, as --save-blend bakes, through Blender's glTF exporter with its defaults).

Run: .venv/bin/python -m benchmarks.bench_web_twin [--program default] [--loads 3] [--plain]
(needs Chromium: scripts/setup_web_tests.sh). Issue 15's target: the tour's
twin at most 10 MB.
"""

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import bpy

from qd_addon.exports import web_twin
from qd_addon.pipeline import bake, scene, web
from tests.web.browser import Browser


def plain_export(program, folder):
    import addon_utils

    built, _, _ = scene.build_scene(scene.SceneOptions(program=program))
    bake.bake_scene(built)
    addon_utils.enable("io_scene_gltf2")
    path = Path(folder) / "plain.glb"
    started = time.monotonic()
    bpy.ops.export_scene.gltf(filepath=str(path), export_format="GLB", export_animations=True)
    return path.stat().st_size, time.monotonic() - started, built.frame_end - built.frame_start + 1


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--program", default="default")
    parser.add_argument("--loads", type=int, default=3, help="page loads to time (the median is printed)")
    parser.add_argument("--plain", action="store_true", help="also export the baked scene plainly, for comparison")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as folder:
        built, preset, animated = scene.build_scene(scene.SceneOptions(program=args.program))
        frames = built.frame_end - built.frame_start + 1
        out = Path(folder) / "twin.html"
        started = time.monotonic()
        web.write_twin(built, preset, animated, out)
        written = time.monotonic() - started
        _, binary, state, _ = web_twin.read_page(out.read_text(encoding="utf-8"))
        print(
            f"{args.program!r}: {frames} frames; twin {out.stat().st_size / 1e6:.2f} MB (the glb's "
            f"binary chunk {len(binary) / 1e6:.2f} MB before base64); morph targets "
            f"{', '.join(f'{name} {count}' for name, count in state['targets'].items())}; written in {written:.1f} s"
        )
        browser = Browser(1280, 720)
        try:
            loads = []
            for _ in range(args.loads):
                started = time.monotonic()
                browser.open(out.as_uri())
                loads.append(time.monotonic() - started)
            errors = browser.console_errors()
        finally:
            browser.close()
        print(
            f"page load in headless Chromium (SwiftShader, 1280x720): median {statistics.median(loads):.2f} s "
            f"of {args.loads} ({', '.join(f'{t:.2f}' for t in loads)}); console errors: {len(errors)}"
        )
        if args.plain:
            size, seconds, frames = plain_export(args.program, folder)
            print(f"plain export of the baked scene: {frames} morph targets, {size / 1e6:.1f} MB in {seconds:.1f} s")
    return 0


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    os._exit(code)  # bpy 4.2 and 4.5 crash or hang at interpreter exit (qd_addon/pipeline/cli.py)
