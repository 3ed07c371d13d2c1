"""The add-on's own files in assets/: found beside the package, never in Blender's install."""

import os
import re

import blf
import bpy
import pytest

from qd_addon.blender import assets

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_the_monospace_font_is_the_repositorys_and_blender_reads_it():
    path = assets.path(assets.MONOSPACE_FONT)
    assert path == os.path.join(REPO, "assets", "fonts", "DejaVuSansMono.woff2")
    font = bpy.data.fonts.load(path)
    try:
        assert font.name == "DejaVu Sans Mono Book"  # the name inside the font file
    finally:
        bpy.data.fonts.remove(font)
    assert blf.load(path) != -1


def test_a_missing_asset_is_named():
    named = os.path.join(REPO, "assets", "fonts", "none.ttf")  # as the system writes a path
    with pytest.raises(FileNotFoundError, match=re.escape(f"qd asset missing: {named}")):
        assets.path("fonts/none.ttf")
