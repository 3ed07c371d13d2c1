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


def test_the_geodesic_ends_where_the_projection_puts_q(tmp_path):
    """Figure 7 for w = (pi/2) k: the path ends at k, drawn in red at k's projected pixel."""
    out = tmp_path / "fig7.png"
    assert plot_paths.main(["--figure", "7", "--w", "0,0,1.5707963", "--resolution", "200x200", "--out", str(out)]) == 0
    image = read_png(out)[::-1, :, :3]
    end = paths.to_slice(np.array([[0.0, 0.0, 0.0, 1.0]]))
    column, row, depth = plot_paths.project(end, (200, 200))
    assert depth[0] > 0  # k faces the viewer
    pixel = image[int(round(row[0])), int(round(column[0]))]
    assert pixel[0] > 0.6 and pixel[2] < 0.4  # red: the end of the path (t = 1)


@pytest.mark.parametrize("arguments, named", [
    (["--figure", "5"], "5"), (["--w", "0,0,4"], "|w| <= pi"), (["--w", "1,2"], "1,2"),
    (["--paths", "0"], "0"), (["--out", "x.jpg"], "x.jpg"), (["--resolution", "9"], "9"),
])
def test_bad_input_is_one_line_exit_2(tmp_path, capsys, monkeypatch, arguments, named):
    monkeypatch.chdir(tmp_path)
    assert plot_paths.main(arguments) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and named in error[0]
    assert list(tmp_path.iterdir()) == []
