"""This package imported by its location, for a process that is given a file and no package.

``blender -b -P scripts/render_movie.py`` from a checkout, a farm bundle's steps and Render
Lesson's child in a Blender of its own start with a script or a line of code, and Blender's
``-P`` and ``--python-expr`` put no folder of theirs on ``sys.path``. Run by its path
(``runpy.run_path``), this file imports the folder holding it as ``qd_addon`` (through
``importlib``, adding nothing to ``sys.path``), after which ``from qd_addon.pipeline import
render`` works as in any other Python. Imported as a module of the package, it does nothing.
Nothing of qd's here: it runs before the package exists.
"""

import importlib.util
import sys
from pathlib import Path

if "qd_addon" not in sys.modules:
    _spec = importlib.util.spec_from_file_location("qd_addon", Path(__file__).resolve().with_name("__init__.py"))
    sys.modules["qd_addon"] = importlib.util.module_from_spec(_spec)
    _spec.loader.exec_module(sys.modules["qd_addon"])
