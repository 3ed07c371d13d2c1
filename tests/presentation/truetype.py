"""Advance widths of a TrueType font for the tests, in ems: read from its 'cmap' and 'hmtx'
tables by the project's own font reader (``qd_addon/pipeline/raster_text.py``, whose outlines
tests/pipeline/test_raster_text.py checks against Blender's)."""

from qd_addon.pipeline.raster_text import Font


def advances(path, characters):
    """{character: advance width in ems} for the font file at ``path``; None where it has no glyph."""
    with open(path, "rb") as handle:
        font = Font(handle.read())
    result = {}
    for character in characters:
        try:
            result[character] = font.advance(font.glyph_index(character))
        except ValueError:
            result[character] = None
    return result
