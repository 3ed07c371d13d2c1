"""Render one chunk of a qd render-farm bundle's frames with stock Blender, no add-on needed:

    blender -b -P scripts/farm_chunk.py -- SCENE.blend FRAMES FOLDER PLAN

A thin entry over ``qd_addon.pipeline.farm_chunk`` (a bundle carries its own copy of it).
"""

import runpy
from pathlib import Path

runpy.run_path(str(Path(__file__).resolve().parents[1] / "qd_addon" / "bootstrap.py"))  # qd_addon, by its location

from qd_addon.pipeline import cli, farm_chunk

if __name__ == "__main__":
    cli.exit_with(farm_chunk.main(cli.command_line_arguments()))
