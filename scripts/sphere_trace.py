"""Sphere trace the unfurling B_{s,t} (or the belt trick B_t) of the belt to a PNG (the appendix).

    python scripts/sphere_trace.py --s 1 --t 0.5 --r0 0.25 --resolution 320x240 --out unfurl.png

Pure numpy, no Blender: the deformed belt is rendered directly as the implicit surface
f∘D^-1, stepping by the value over eq. 32's Lipschitz bound (qd_addon/core/sphere_tracing.py).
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

from qd_addon.core import sphere_tracing  # noqa: E402


class UsageError(Exception):
    """Bad input on the command line: reported in one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise UsageError(message)


def _resolution(text):
    try:
        width, height = (int(part) for part in text.lower().split("x"))
    except ValueError:
        raise UsageError(f"--resolution must be WxH such as 320x240, got {text!r}") from None
    return width, height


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
    parser = _Parser(prog="sphere_trace.py", description=__doc__.splitlines()[0])
    parser.add_argument("--s", type=float, default=1.0, help="the twist s in [-1, 1] (default 1)")
    parser.add_argument("--t", type=float, default=0.5, help="the time t in [0, 1] (default 0.5)")
    parser.add_argument("--r0", type=float, default=0.25, help="the inner radius, 0 < r0 < 1 (default 0.25)")
    parser.add_argument("--family", choices=sphere_tracing.FAMILIES, default="unfurling",
                        help="unfurling B_{s,t} (eq. 11) or belt_trick B_t (eq. 10, ignores --s)")
    parser.add_argument("--resolution", default="320x240", help="WxH (default 320x240)")
    parser.add_argument("--camera", default=",".join(map(str, camera.position)),
                        help="camera position X,Y,Z, looking at the origin with +j up")
    parser.add_argument("--fov", type=float, default=camera.fov_y, help="vertical field of view in degrees")
    parser.add_argument("--out", type=Path, default=Path("unfurl.png"), help="the PNG to write")
    args = parser.parse_args(argv)
    args.resolution = _resolution(args.resolution)
    args.camera = _vector(args.camera)
    if args.out.suffix.lower() != ".png":
        raise UsageError(f"--out {args.out}: expected a .png path")
    if args.out.is_dir():
        raise UsageError(f"cannot write {args.out}: it is a folder")
    return args


def write_atomically(path, rgb):
    """Write the PNG beside ``path`` first, then move it into place; UsageError if it cannot."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, partial = tempfile.mkstemp(dir=path.parent, prefix=".partial-", suffix=".png")
    except OSError as error:
        raise UsageError(f"cannot write {path}: {error.strerror}") from None
    os.close(handle)
    try:
        sphere_tracing.write_png(partial, rgb)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(partial, 0o666 & ~umask)  # mkstemp makes the file private
        os.replace(partial, path)
    except BaseException:
        os.unlink(partial)
        raise


def main(argv):
    started = time.monotonic()
    try:
        args = parse_arguments(argv)
        camera = sphere_tracing.Camera(position=args.camera, fov_y=args.fov)
        width, height = args.resolution
        rgb, hit = sphere_tracing.render(args.s, args.t, args.r0, width, height, camera, args.family)
        write_atomically(args.out, rgb)
    except (UsageError, ValueError, OSError) as error:
        print(f"sphere_trace.py: error: {error}", file=sys.stderr)
        return 2
    print(f"wrote {args.out} ({width}x{height}, {hit.mean():.1%} of pixels on the belt) "
          f"in {time.monotonic() - started:.1f}s")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
