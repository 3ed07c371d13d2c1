"""Render one chunk of a qd render-farm bundle's frames with stock Blender, no add-on needed:

    blender -b -P scripts/farm_chunk.py -- SCENE.blend FRAMES FOLDER PLAN

A thin entry over ``qd_addon.pipeline.farm_chunk`` (a bundle carries its own copy of it).
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository: Blender's -P does not add it

from qd_addon.pipeline import cli, farm_chunk

if __name__ == "__main__":
    cli.exit_with(farm_chunk.main(cli.command_line_arguments()))
