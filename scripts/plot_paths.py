"""Plot quaternion paths on the S^2 slice of S^3 as a PNG, as figures 4, 6 and 7 draw them.

    python scripts/plot_paths.py --figure 4 --out fig4.png           the belt trick, t = 0 .. 1
    python scripts/plot_paths.py --figure 6 --out fig6.png           the unfurling at s = 1, t = 0 .. 1
    python scripts/plot_paths.py --figure 7 --w 0,0,2 --out fig7.png a belt's geodesic from 1 to e^w

The slice is the sphere of unit quaternions with zero j part (qd_addon.core.paths): 1 at the
top, -1 at the bottom. It is drawn in parallel projection, seen from above the i-k plane; the
far side of the sphere is drawn faint. Paths run from blue (t = 0) to red (t = 1). Numpy only.
Bad input prints one line naming it and exits with status 2.
"""

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository, for its packages

from qd_addon.core import paths  # noqa: E402
from qd_addon.core.belt import check_state  # noqa: E402
from scripts.qd_pipeline import cli  # noqa: E402
from scripts.qd_pipeline.cli import Parser, UsageError, png_path, resolution, write_png_atomically  # noqa: E402

VIEW = np.array([0.45, 1.0, 0.35])  # towards the viewer (k, as in section 2.2), in slice coordinates (i, k, r)
BACKGROUND, OUTLINE = np.array([1.0, 1.0, 1.0]), np.array([0.55, 0.58, 0.65])


def families(figure, w, count):
    """The quaternion paths of a figure, each (samples, 4), with their parameter in [0, 1]."""
    ts = np.linspace(0.0, 1.0, count)
    if figure == 4:
        return [(t, paths.belt_trick_path(t, 257)) for t in ts]
    if figure == 6:
        return [(t, paths.unfurling_path(1.0, t, 257)) for t in ts]
    return [(1.0, paths.belt_path(w, 257))]


def project(points, size):
    """Parallel projection to pixel coordinates (column, row from the top) and depth."""
    toward = VIEW / np.linalg.norm(VIEW)
    right = np.cross([0.0, 0.0, 1.0], toward)
    right /= np.linalg.norm(right)
    up = np.cross(toward, right)
    scale = 0.42 * min(size)
    columns = size[0] / 2 + scale * points @ right
    rows = size[1] / 2 - scale * points @ up
    return columns, rows, points @ toward


def stamp(image, columns, rows, colour, radius):
    """Paint discs of ``radius`` pixels at the given (dense) curve points."""
    height, width, _ = image.shape
    for dc in range(-radius, radius + 1):
        for dr in range(-radius, radius + 1):
            if dc * dc + dr * dr > radius * radius:
                continue
            c, r = np.round(columns).astype(int) + dc, np.round(rows).astype(int) + dr
            inside = (c >= 0) & (c < width) & (r >= 0) & (r < height)
            image[r[inside], c[inside]] = colour


def draw_curve(image, points, colour, radius):
    """A curve through ``points`` (slice coordinates), faint where it is behind the sphere."""
    dense = np.concatenate([np.linspace(a, b, 24, endpoint=False) for a, b in zip(points[:-1], points[1:])])
    columns, rows, depth = project(dense, (image.shape[1], image.shape[0]))
    faint = 0.35 * colour + 0.65 * BACKGROUND
    stamp(image, columns[depth < 0], rows[depth < 0], faint, max(1, radius - 1))
    stamp(image, columns[depth >= 0], rows[depth >= 0], colour, radius)


def plot(figure, w, count, size, supersample=3):
    """The figure's paths on the slice sphere, as an RGB image (height, width, 3)."""
    width, height = size[0] * supersample, size[1] * supersample
    image = np.tile(BACKGROUND, (height, width, 1))
    angles = np.linspace(0.0, 2.0 * np.pi, 721)
    toward = VIEW / np.linalg.norm(VIEW)
    right = np.cross([0.0, 0.0, 1.0], toward)
    right /= np.linalg.norm(right)
    up = np.cross(toward, right)
    outline = np.outer(np.cos(angles), right) + np.outer(np.sin(angles), up)
    equator = np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], axis=1)
    draw_curve(image, outline + 1e-9 * toward, OUTLINE, supersample)
    draw_curve(image, equator, OUTLINE, supersample)
    for t, quaternions in families(figure, w, count):
        colour = np.array([0.15 + 0.75 * t, 0.25, 0.9 - 0.75 * t])
        draw_curve(image, paths.to_slice(quaternions), colour, 2 * supersample)
    for pole in ((0.0, 0.0, 1.0), (0.0, 0.0, -1.0)):
        columns, rows, _ = project(np.array([pole]), (width, height))
        stamp(image, columns, rows, np.zeros(3), 4 * supersample)
    return image.reshape(size[1], supersample, size[0], supersample, 3).mean(axis=(1, 3))


def parse_arguments(argv):
    parser = Parser(prog="plot_paths.py", description=__doc__.splitlines()[0])
    parser.add_argument("--figure", type=int, choices=(4, 6, 7), default=4)
    parser.add_argument("--w", default="0,0,2", help="figure 7: the belt's geodesic w = X,Y,Z, |w| <= pi")
    parser.add_argument("--paths", type=int, default=5, help="figures 4 and 6: how many values of t (default 5)")
    parser.add_argument("--resolution", default="480x480")
    parser.add_argument("--out", type=Path, default=Path("paths.png"))
    args = parser.parse_args(argv)
    args.resolution = resolution(args.resolution, example="480x480")
    try:
        args.w = check_state([float(c) for c in args.w.split(",")])
    except ValueError as error:
        raise UsageError(f"--w {args.w!r}: {error}") from None
    if not 1 <= args.paths <= 50:
        raise UsageError(f"--paths must be between 1 and 50, got {args.paths}")
    png_path(args.out)
    return args


def plot_to_file(argv):
    started = time.monotonic()
    args = parse_arguments(argv)
    write_png_atomically(args.out, plot(args.figure, args.w, args.paths, args.resolution))
    print(f"wrote {args.out} in {time.monotonic() - started:.1f}s")


def main(argv):
    """The command: its exit status (see ``cli.run``)."""
    return cli.run("plot_paths.py", plot_to_file, argv)


if __name__ == "__main__":
    cli.exit_with(main(sys.argv[1:]))
