"""Independent references for the add-on tests: what the belt should be at a frame."""

import bpy
import numpy as np

from qd_addon.core import Demonstrator, belt as core_belt


def expected_states(program, start=None):
    """The states a program passes through, one per frame, after the start state."""
    demonstrator = Demonstrator() if start is None else Demonstrator.from_geodesic(start)
    return [demonstrator.state] + demonstrator.run(program)


def evaluated_vertices(obj):
    """Vertex positions of the object's evaluated mesh, as Blender's depsgraph sees them."""
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = evaluated.to_mesh()
    positions = np.empty(3 * len(mesh.vertices), dtype=np.float32)
    mesh.vertices.foreach_get("co", positions)
    evaluated.to_mesh_clear()
    return positions.reshape(-1, 3)


def ribbon(settings, w):
    return core_belt.ribbon_vertices(w, settings.samples, settings.half_width, settings.thickness,
                                     settings.length, settings.spine_method)
