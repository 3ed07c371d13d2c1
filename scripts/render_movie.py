"""Render quaternion demonstrator movies and stills: the paper's figures, programs, the tour.

    blender -b -P scripts/render_movie.py -- [options]     (a Blender 4.2 or newer)
    python scripts/render_movie.py [options]               (the bpy module)

A thin entry over the extension's own renderer, ``qd_addon.pipeline.render``, which the installed
extension runs as ``blender --command qd render [options]``; ``--help`` lists the options.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository: Blender's -P does not add it

from qd_addon.pipeline import cli, render

if __name__ == "__main__":
    cli.exit_with(render.main(cli.command_line_arguments()))
