"""Render quaternion demonstrator movies and stills: the paper's figures, programs, the tour.

    blender -b -P scripts/render_movie.py -- [options]     (a Blender 4.2 or newer)
    python scripts/render_movie.py [options]               (the bpy module)

A thin entry over the extension's own renderer, ``qd_addon.pipeline.render``, which the installed
extension runs as ``blender --command qd render [options]``; ``--help`` lists the options.
"""

import runpy
from pathlib import Path

runpy.run_path(str(Path(__file__).resolve().parents[1] / "qd_addon" / "bootstrap.py"))  # qd_addon, by its location

from qd_addon.pipeline import cli, render

if __name__ == "__main__":
    cli.exit_with(render.main(cli.command_line_arguments()))
