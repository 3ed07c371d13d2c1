"""scripts/plot_paths.py: the figures' paths drawn where the projection puts them."""

import numpy as np
import pytest

from qd_addon.core import paths
from scripts import plot_paths
from tests.pipeline.conftest import read_png


@pytest.mark.parametrize("figure", [4, 6, 7])
def test_each_figure_is_drawn(tmp_path, figure):
    out = tmp_path / f"fig{figure}.png"
    assert plot_paths.main(["--figure", str(figure), "--resolution", "200x160", "--out", str(out)]) == 0
    image = read_png(out)[::-1, :, :3]  # top row first
    assert image.shape == (160, 200, 3)
    coloured = (np.abs(image[..., 0] - image[..., 2]) > 0.3).sum()  # the blue-to-red paths
    assert coloured > 200


def plotted(tmp_path, *arguments, size="240x240"):
    out = tmp_path / "plot.png"
    assert plot_paths.main([*arguments, "--resolution", size, "--out", str(out)]) == 0
    return read_png(out)[::-1, :, :3]  # top row first


def path_end(image):
    """The (column, row) of the path's end: its reddest pixels (s = 1 on the scale; faint behind
    the sphere), above the legend."""
    score = image[..., 0] - image[..., 2]
    score[int(0.72 * len(image)) :] = 0
    rows, columns = np.nonzero(score > score.max() - 0.05)
    assert score.max() > 0.2 and len(rows) > 5
    return np.median(columns), np.median(rows)


def ink(image):
    return image.max(axis=-1) < 0.3  # the labels' near-black


def test_the_geodesic_ends_where_the_projection_puts_q(tmp_path):
    """Figure 7 for w = (pi/2) k: the path ends at k, drawn in red at k's projected pixel."""
    image = plotted(tmp_path, "--figure", "7", "--w", "0,0,1.5707963", size="200x200")
    end = paths.to_slice(np.array([[0.0, 0.0, 0.0, 1.0]]))
    column, row, depth = plot_paths.project(end, (200, 200))
    assert depth[0] > 0  # k faces the viewer
    red_column, red_row = path_end(image)
    assert abs(red_column - column[0]) < 4 and abs(red_row - row[0]) < 8


@pytest.mark.parametrize("w, side", [("1.5707963,0,0", 1), ("-1.5707963,0,0", -1)])
def test_i_points_right_as_on_the_demonstrator(tmp_path, w, side):
    """A belt turned about i (q = i) has its path end on the right of the picture, about -i on the
    left, level with the sphere's middle; the path starts at the top, at 1."""
    image = plotted(tmp_path, "--figure", "7", f"--w={w}")
    column, row = path_end(image)
    assert side * (column - 120) > 0.2 * 240
    blue = image[..., 2] - image[..., 0] > 0.5
    rows, _ = np.nonzero(blue[:190])  # above the legend
    assert np.median(rows) < row - 0.15 * 240  # s = 0, at 1, above the end


def test_the_points_the_slice_and_the_scale_are_labelled(tmp_path):
    """Ink where the labels belong: 1 above the north pole, -1 under the south pole, i right of
    the sphere, -i left of it (faint: behind), k beside its dot; the scale t = 0 (blue) to
    t = 1 (red) with its words at its ends, and the slice's name under it."""
    size = 480
    image = plotted(tmp_path, "--figure", "4", size=f"{size}x{size}")
    dark = ink(image)
    placed = {label: plot_paths.project(np.array([point]), (size, size)) for label, point in plot_paths.POINTS}

    def box(label, dx, dy, half=14):
        column, row = int(placed[label][0][0] + dx), int(placed[label][1][0] + dy)
        return image[row - half : row + half, column - half : column + half]

    assert ink(box("1", 0, -36)).sum() > 30 and ink(box("1", 0, 24)).sum() < 5  # above it, not inside the sphere
    assert ink(box("i", 24, 0)).sum() > 20
    assert (box(plot_paths.MINUS + "i", -34, 0, 20).max(axis=-1) < 0.75).sum() > 30  # grey: the far side
    assert (box(plot_paths.MINUS + "1", 0, 30, 20).max(axis=-1) < 0.75).sum() > 30
    assert ink(box("k", 20, 0, 10)).sum() > 20
    narrow = np.nonzero(ink(box("i", 24, 0)).any(axis=0))[0]
    wide = np.nonzero(ink(box("1", 0, -36)).any(axis=0))[0]
    assert np.ptp(narrow) < np.ptp(wide)  # an i, narrower than a 1
    scale = image[size - 92 : size - 88]  # the colour bar's rows
    bar = np.nonzero((np.abs(scale[..., 0] - scale[..., 2]) > 0.5).any(axis=0))[0]
    left, right = image[size - 90, bar[0] + 2], image[size - 90, bar[-1] - 2]
    assert left[2] > 0.8 and left[0] < 0.3 and right[0] > 0.8 and right[2] < 0.3  # blue t = 0, red t = 1
    words = dark[size - 105 : size - 75]
    assert words[:, : bar[0]].sum() > 40 and words[:, bar[-1] :].sum() > 40  # "t = 0" and "t = 1"
    assert dark[size - 70 :].sum() > 400  # what is plotted, and the slice's name


@pytest.mark.parametrize(
    "arguments, named",
    [
        (["--figure", "5"], "5"),
        (["--w", "0,0,4"], "|w| <= pi"),
        (["--w", "1,2"], "1,2"),
        (["--paths", "0"], "0"),
        (["--out", "x.jpg"], "x.jpg"),
        (["--resolution", "9"], "9"),
    ],
)
def test_bad_input_is_one_line_exit_2(tmp_path, capsys, monkeypatch, arguments, named):
    monkeypatch.chdir(tmp_path)
    assert plot_paths.main(arguments) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and named in error[0]
    assert list(tmp_path.iterdir()) == []
