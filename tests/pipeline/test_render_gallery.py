"""scripts/render_gallery.py: each still rendered at the movies' size and written scaled down."""

import numpy as np

from qd_addon.pipeline import render as render_movie
from scripts import render_gallery
from tests.pipeline.conftest import read_png


def test_a_still_is_written_at_the_shown_size_each_pixel_a_blocks_mean(tmp_path):
    arguments = ["--program", "ijk", "--resolution", "64x36", "--samples", "1"]
    assert render_gallery.render_still(arguments, tmp_path / "ijk.png", 2) == 0
    assert render_movie.main([*arguments, "--out", str(tmp_path / "full.png")]) == 0
    full, shown = read_png(tmp_path / "full.png")[..., :3], read_png(tmp_path / "ijk.png")[..., :3]
    assert shown.shape == (18, 32, 3)
    blocks = (full[0::2, 0::2] + full[1::2, 0::2] + full[0::2, 1::2] + full[1::2, 1::2]) / 4
    np.testing.assert_allclose(shown, blocks, atol=0.5 / 255 + 1e-6)  # 8 bits a channel
    assert sorted(path.name for path in tmp_path.iterdir()) == ["full.png", "ijk.png"]


def test_a_shown_size_that_does_not_divide_the_rendered_one_is_refused(tmp_path, capsys):
    assert render_gallery.main(["--resolution", "1280x720", "--shown", "500x300", "--out", str(tmp_path)]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert "--shown 500x300" in line and not list(tmp_path.iterdir())
