"""Files the add-on and the pipeline load rather than build, in the repository's ``assets/``.

The folder sits beside the add-on package and is packed into the extension zip, so a path
found here holds wherever qd runs: an installed extension, the repository under the bpy
module, or any Blender build (a distribution's Blender keeps its own data elsewhere than
beside its binary).
"""

from pathlib import Path

FOLDER = Path(__file__).resolve().parents[2] / "assets"
# The DejaVu fonts, licence in fonts/LICENSE-DejaVu.txt: DejaVu Sans Mono for the viewport's
# readout, DejaVu Sans and DejaVu Sans Bold (subset to presentation.typeset's glyphs) for the movies'.
MONOSPACE_FONT = "fonts/DejaVuSansMono.woff2"


def path(name):
    """The absolute path of the asset ``name`` (relative to ``assets/``, e.g. MONOSPACE_FONT)."""
    found = FOLDER / name
    if not found.is_file():
        raise FileNotFoundError(f"qd asset missing: {found}")
    return str(found)
