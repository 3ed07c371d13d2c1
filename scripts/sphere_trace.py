"""Sphere trace the unfurling B_{s,t} (or the belt trick B_t) of the belt to a PNG (the appendix).

    python scripts/sphere_trace.py --s 1 --t 0.5 --r0 0.25 --resolution 320x240 --out unfurl.png

Pure numpy, no Blender: the deformed belt is rendered directly as the implicit surface
f∘D^-1, stepping by the value over the Lipschitz constant of the appendix (eq. 32, corrected
for the shear: qd_addon/core/sphere_tracing.py).
Bad input prints one line naming it and exits with status 2.
"""

import runpy
import sys
import time
from pathlib import Path

runpy.run_path(str(Path(__file__).resolve().parents[1] / "qd_addon" / "bootstrap.py"))  # qd_addon, by its location

from qd_addon.core import sphere_tracing
from qd_addon.pipeline import cli
from qd_addon.pipeline.cli import Parser, UsageError, png_path, resolution, write_png_atomically


def _vector(text):
    try:
        values = tuple(float(part) for part in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 3:
        raise UsageError(f"--camera must be X,Y,Z such as 1.2,2,2.2, got {text!r}")
    return values


def parse_arguments(argv):
    camera = sphere_tracing.Camera()
    parser = Parser(prog="sphere_trace.py", description=__doc__.splitlines()[0])
    parser.add_argument("--s", type=float, default=1.0, help="the twist s in [-1, 1] (default 1)")
    parser.add_argument("--t", type=float, default=0.5, help="the time t in [0, 1] (default 0.5)")
    parser.add_argument("--r0", type=float, default=0.25, help="the inner radius, 0 < r0 < 1 (default 0.25)")
    parser.add_argument(
        "--family",
        choices=sphere_tracing.FAMILIES,
        default="unfurling",
        help="unfurling B_{s,t} (eq. 11) or belt_trick B_t (eq. 10, ignores --s)",
    )
    parser.add_argument("--resolution", default="320x240", help="WxH (default 320x240)")
    parser.add_argument(
        "--camera",
        default=",".join(map(str, camera.position)),
        help="camera position X,Y,Z, looking at the origin with +j up",
    )
    parser.add_argument("--fov", type=float, default=camera.fov_y, help="vertical field of view in degrees")
    parser.add_argument("--out", type=Path, default=Path("unfurl.png"), help="the PNG to write")
    args = parser.parse_args(argv)
    args.resolution = resolution(args.resolution, example="320x240", low=1)
    args.camera = _vector(args.camera)
    png_path(args.out)
    return args


def trace_to_file(argv):
    started = time.monotonic()
    args = parse_arguments(argv)
    camera = sphere_tracing.Camera(position=args.camera, fov_y=args.fov)
    width, height = args.resolution
    try:
        rgb, hit = sphere_tracing.render(args.s, args.t, args.r0, width, height, camera, args.family)
    except ValueError as error:  # s, t, r0 or the camera out of range
        raise UsageError(str(error)) from None
    write_png_atomically(args.out, rgb)
    print(
        f"wrote {args.out} ({width}x{height}, {hit.mean():.1%} of pixels on the belt) "
        f"in {time.monotonic() - started:.1f}s"
    )


def main(argv):
    """The command: its exit status (see ``cli.run``)."""
    return cli.run("sphere_trace.py", trace_to_file, argv)


if __name__ == "__main__":
    cli.exit_with(main(sys.argv[1:]))
