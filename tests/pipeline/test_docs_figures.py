"""The figures the documentation states about the tour and its stills are the tour's: its frames,
seconds and rendered frames (docs/rendering.md, docs/testing.md), the farm recipe's chunks
covering its frames (docs/farm.md), and the README's image naming what the still shows."""

import re
from pathlib import Path

import pytest

from qd_addon.pipeline import holds, presets, readout_glyphs
from qd_addon.pipeline import scene as scene_module

REPO = Path(__file__).resolve().parents[2]
DOCS = {
    name: (REPO / name).read_text(encoding="utf-8")
    for name in ("README.md", "docs/rendering.md", "docs/testing.md", "docs/farm.md")
}


def number(text):
    return int(text.replace(",", ""))


@pytest.fixture(scope="module")
def tour():
    """(frames, seconds to a tenth, rendered frames, held frames rendered, frames in motion) of the
    tour at 30 fps, counted from the built scene (``holds.distinct_frames``: what a movie renders)."""
    built, _, _ = scene_module.build_scene(scene_module.SceneOptions(resolution=(64, 36)))
    frames = list(range(built.frame_start, built.frame_end + 1))
    new = holds.distinct_frames(built, frames)
    held = [fresh and n + 1 < len(new) and not new[n + 1] for n, fresh in enumerate(new)]
    return len(frames), round(len(frames) / 30, 1), sum(new), sum(held), sum(new) - sum(held)


def test_the_tours_frames_seconds_and_rendered_frames_are_stated_as_they_are(tour):
    frames, seconds, rendered, held, moving = tour
    rendering = " ".join(DOCS["docs/rendering.md"].split())
    stated = re.findall(
        r"\(([\d.]+) s at 30 fps with the closing hold: ([\d,]+) frames, of which ([\d,]+) are rendered", rendering
    )
    assert [(float(s), number(f), number(r)) for s, f, r in stated] == [(seconds, frames, rendered)]
    movie = re.findall(
        r"The default movie is the tour at 1280x720 in Workbench, ([\d,]+) frames, ([\d,]+) of them rendered", rendering
    )
    assert [(number(f), number(r)) for f, r in movie] == [(frames, rendered)]
    assert re.findall(r"in the tour (\d+) held frames and (\d+) in motion", rendering) == [(str(held), str(moving))]
    testing = " ".join(DOCS["docs/testing.md"].split())
    assert [(number(a), number(b)) for a, b in re.findall(r"\(([\d,]+) new frames of ([\d,]+)\)", testing)] == [
        (rendered, frames)
    ]


def test_the_farm_recipes_chunks_cover_the_tours_frames(tour):
    frames = tour[0]
    farm = DOCS["docs/farm.md"]
    chunks = [tuple(map(int, pair)) for pair in re.findall(r"--program default --frames (\d+):(\d+)", farm)]
    assert chunks and chunks[0][0] == 1 and chunks[-1][1] == frames
    assert all(a[1] + 1 == b[0] for a, b in zip(chunks, chunks[1:]))
    assert f"tour's {frames:,} frames" in " ".join(farm.split())


def test_the_readmes_image_names_the_caption_and_the_readout_its_still_shows():
    """docs/gallery/fig3.png is the fig3 preset's best still (``scripts/render_gallery.py``): the
    caption and the readout's first value the README's description quotes are those shown there."""
    (description,) = re.findall(r"!\[([^\]]*)\]\(docs/gallery/fig3\.png\)", DOCS["README.md"])
    caption, value = re.findall(r'"([^"]*)"', description)
    built, preset, animated = scene_module.build_scene(scene_module.SceneOptions(program="fig3", resolution=(64, 36)))
    built.frame_set(presets.key_frames(built, animated, preset)["best"])
    shown = [obj["qd_caption"] for obj in built.objects if "qd_caption" in obj and not obj.hide_render]
    (readout,) = [obj for obj in built.objects if obj.get("qd_belt") is not None]
    assert shown == [caption]
    assert readout_glyphs.text_of(readout).startswith(value)


def test_the_readmes_still_is_what_the_gallery_script_renders_now(tmp_path):
    """docs/gallery/fig3.png, rendered again as ``scripts/render_gallery.py`` renders it (Workbench
    at the movies' 1280x720, written at 640x360), is the same picture: the gallery is current."""
    from scripts import render_gallery
    from tests.pipeline.conftest import read_png

    arguments = ["--program", "fig3", "--engine", "workbench", "--resolution", "1280x720", "--samples", "8"]
    assert render_gallery.render_still([*arguments, "--still-frame", "best"], tmp_path / "fig3.png", 2) == 0
    now, kept = (read_png(path)[..., :3] for path in (tmp_path / "fig3.png", REPO / "docs" / "gallery" / "fig3.png"))
    assert now.shape == kept.shape == (360, 640, 3)
    difference = abs(now - kept).max(axis=2)
    assert difference.mean() <= 1 / 255 and (difference > 8 / 255).mean() <= 0.002, difference.mean() * 255
