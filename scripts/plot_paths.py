"""Plot quaternion paths on the S^2 slice of S^3 as a PNG, as figures 4, 6 and 7 draw them.

    python scripts/plot_paths.py --figure 4 --out fig4.png           the belt trick, t = 0 .. 1
    python scripts/plot_paths.py --figure 6 --out fig6.png           the unfurling at s = 1, t = 0 .. 1
    python scripts/plot_paths.py --figure 7 --w 0,0,2 --out fig7.png a belt's geodesic from 1 to e^w

The slice is the sphere of unit quaternions r + xi + zk with zero j part (qd_addon.core.paths).
It is drawn in the demonstrator's own orientation (section 2.2: i right, j up, k towards the
viewer), with the real part standing where the demonstrator has j: i points right, 1 is the
north pole and -1 the south pole, k points towards the viewer. The frame (i, 1, k) is then
right-handed like the demonstrator's (i, j, k), and a belt turned about i or k has its path
on the side of its axis on the stand. The sphere is seen in parallel projection from the
camera's side of the movies (a little to the right of k and above the i-k circle, which is
drawn); the far side of the sphere is faint. The points 1, -1, i, -i, k and -k are marked and
labelled, the slice is named, and a legend gives the colour scale of the paths' parameter:
figures 4 and 6 colour each path by its t from 0 (blue) to 1 (red); figure 7 colours the
geodesic gamma(s) = e^(s w) along itself, from s = 0 (at 1) to s = 1 (at q).

Numpy only: the labels are glyphs of the DejaVu Sans font in assets/fonts, filled by
qd_addon/pipeline/raster_text.py (a picture of its own font, the same as the movies' text,
with no Blender or imaging library to install). Bad input prints one line naming it and exits
with status 2.
"""

import runpy
import sys
import time
from pathlib import Path

import numpy as np

runpy.run_path(str(Path(__file__).resolve().parents[1] / "qd_addon" / "bootstrap.py"))  # qd_addon, by its location

from qd_addon.core import paths
from qd_addon.core.belt import check_state
from qd_addon.pipeline import cli, raster_text
from qd_addon.pipeline.cli import Parser, UsageError, png_path, resolution, write_png_atomically
from qd_addon.presentation.typeset import MINUS

AZIMUTH, ELEVATION = 0.35, 0.38  # radians: the viewer from +k towards +i, and above the i-k circle
BACKGROUND, OUTLINE, INK = np.array([1.0, 1.0, 1.0]), np.array([0.55, 0.58, 0.65]), np.array([0.08, 0.08, 0.1])
# The marked points: (label, slice coordinates (i, 1, k)).
POINTS = (
    ("1", (0.0, 1.0, 0.0)),
    (MINUS + "1", (0.0, -1.0, 0.0)),
    ("i", (1.0, 0.0, 0.0)),
    (MINUS + "i", (-1.0, 0.0, 0.0)),
    ("k", (0.0, 0.0, 1.0)),
    (MINUS + "k", (0.0, 0.0, -1.0)),
)
SLICE_NAME = "j = 0 slice, r + xi + zk"
PARAMETER = {
    4: ("t", "the belt trick B(t)"),
    6: ("t", "the unfurling B(1, t)"),
    7: ("s", "the belt's geodesic e^(sw) from 1 to q"),
}


def view():
    """The view's right, up and towards-the-viewer directions in slice coordinates (i, 1, k)."""
    toward = np.array([np.cos(ELEVATION) * np.sin(AZIMUTH), np.sin(ELEVATION), np.cos(ELEVATION) * np.cos(AZIMUTH)])
    right = np.cross([0.0, 1.0, 0.0], toward)
    right /= np.linalg.norm(right)
    return right, np.cross(toward, right), toward


def colour_at(parameter):
    """The colour scale: blue at 0 to red at 1."""
    parameter = np.asarray(parameter, dtype=float)[..., None]
    return np.array([0.15, 0.25, 0.9]) * (1 - parameter) + np.array([0.9, 0.25, 0.15]) * parameter


def families(figure, w, count):
    """The quaternion paths of a figure, each (samples, 4), with their parameter in [0, 1]."""
    ts = np.linspace(0.0, 1.0, count)
    if figure == 4:
        return [(t, paths.belt_trick_path(t, 257)) for t in ts]
    if figure == 6:
        return [(t, paths.unfurling_path(1.0, t, 257)) for t in ts]
    return [(None, paths.belt_path(w, 257))]


def geometry(size):
    """The sphere's centre (column, row) and radius in pixels: room for the legend at the bottom."""
    radius = 0.28 * min(size[0], size[1])
    return (size[0] / 2, 0.4 * size[1]), radius


def project(points, size):
    """Parallel projection to pixel coordinates (column, row from the top) and depth."""
    right, up, toward = view()
    (column, row), scale = geometry(size)
    return column + scale * points @ right, row - scale * points @ up, points @ toward


def stamp(image, columns, rows, colours, radius):
    """Paint discs of ``radius`` pixels at the given (dense) curve points, in one colour or one each."""
    height, width, _ = image.shape
    colours = np.broadcast_to(colours, (len(columns), 3))
    for dc in range(-radius, radius + 1):
        for dr in range(-radius, radius + 1):
            if dc * dc + dr * dr > radius * radius:
                continue
            c, r = np.round(columns).astype(int) + dc, np.round(rows).astype(int) + dr
            inside = (c >= 0) & (c < width) & (r >= 0) & (r < height)
            image[r[inside], c[inside]] = colours[inside]


def draw_curve(image, points, colours, radius):
    """A curve through ``points`` (slice coordinates) in one colour or one a point, faint where it
    is behind the sphere."""
    colours = np.broadcast_to(colours, (len(points), 3))
    weights = np.linspace(0.0, 1.0, 24, endpoint=False)[None, :, None]
    dense = (points[:-1, None] * (1 - weights) + points[1:, None] * weights).reshape(-1, 3)
    shades = (colours[:-1, None] * (1 - weights) + colours[1:, None] * weights).reshape(-1, 3)
    columns, rows, depth = project(dense, (image.shape[1], image.shape[0]))
    behind = depth < 0
    stamp(image, columns[behind], rows[behind], 0.35 * shades[behind] + 0.65 * BACKGROUND, max(1, radius - 1))
    stamp(image, columns[~behind], rows[~behind], shades[~behind], radius)


def draw_text(image, text, column, row, size, anchor=(0.5, 0.5), colour=INK):
    """``text`` at ``size`` pixels an em, its box placed so that ``anchor`` (fractions of its width
    and of its height, from the top left) falls at (column, row)."""
    mask, _ = raster_text.text_mask(text, size)
    height, width = mask.shape
    left, top = int(round(column - anchor[0] * width)), int(round(row - anchor[1] * height))
    rows, columns = (
        slice(max(top, 0), min(top + height, image.shape[0])),
        slice(max(left, 0), min(left + width, image.shape[1])),
    )
    cover = mask[rows.start - top : rows.stop - top, columns.start - left : columns.stop - left, None]
    image[rows, columns] = image[rows, columns] * (1 - cover) + np.asarray(colour) * cover


def label_points(image, size, unit):
    """The six points on the axes, each a dot with its label outside the sphere's disc or beside
    the dot (k and -k lie inside the disc)."""
    (centre_column, centre_row), _ = geometry(size)
    for label, point in POINTS:
        columns, rows, depth = project(np.array([point]), size)
        front = depth[0] >= -1e-9
        colour = INK if front else 0.45 * INK + 0.55 * BACKGROUND
        stamp(image, columns, rows, colour, max(1, round(1.6 * unit)))
        outward = np.array([columns[0] - centre_column, rows[0] - centre_row])
        if np.linalg.norm(outward) < 0.5 * geometry(size)[1]:  # inside the disc: beside the dot, to the right
            offset, anchor = (3.5 * unit, 0.0), (0.0, 0.5)
        else:
            outward /= np.linalg.norm(outward)
            offset = 7 * unit * outward
            anchor = (0.5 - 0.5 * outward[0], 0.5 - 0.5 * outward[1])  # the box's near side at the offset
        draw_text(image, label, columns[0] + offset[0], rows[0] + offset[1], 9 * unit, anchor, colour)


def legend(image, size, figure, unit):
    """Under the sphere: the colour scale of the paths' parameter, then what is plotted on which slice."""
    name, what = PARAMETER[figure]
    width, height = size
    left, right, row = 0.32 * width, 0.68 * width, height - 30 * unit
    columns = np.linspace(left, right, 200)
    stamp(image, columns, np.full(200, row), colour_at(np.linspace(0, 1, 200)), max(1, round(2 * unit)))
    draw_text(image, f"{name} = 0", left - 3 * unit, row, 7.5 * unit, (1.0, 0.6))
    draw_text(image, f"{name} = 1", right + 3 * unit, row, 7.5 * unit, (0.0, 0.6))
    draw_text(image, what, width / 2, height - 17 * unit, 6.5 * unit, (0.5, 0.6))
    draw_text(image, f"on the {SLICE_NAME}", width / 2, height - 7 * unit, 6.5 * unit, (0.5, 0.6))


def plot(figure, w, count, size, supersample=3):
    """The figure's paths on the labelled slice sphere, as an RGB image (height, width, 3)."""
    width, height = size[0] * supersample, size[1] * supersample
    unit = min(size) / 160 * supersample  # the labels' scale: 1 at a 160-pixel picture
    image = np.tile(BACKGROUND, (height, width, 1))
    angles = np.linspace(0.0, 2.0 * np.pi, 721)
    right, up, toward = view()
    outline = np.outer(np.cos(angles), right) + np.outer(np.sin(angles), up)
    circle = np.stack([np.cos(angles), np.zeros_like(angles), np.sin(angles)], axis=1)  # the pure quaternions
    draw_curve(image, outline + 1e-9 * toward, OUTLINE, supersample)
    draw_curve(image, circle, OUTLINE, supersample)
    for t, quaternions in families(figure, w, count):
        colours = colour_at(np.linspace(0.0, 1.0, len(quaternions)) if t is None else t)
        draw_curve(image, paths.to_slice(quaternions), colours, 2 * supersample)
    label_points(image, (width, height), unit)
    legend(image, (width, height), figure, unit)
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
