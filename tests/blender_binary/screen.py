"""What the GUI tests measure on the screen (numpy only, Blender's objects taken as they come:
used by gui_script.py inside the real binary, by test_gui.py and by the bpy module's tests):
lines of ink in a screenshot and the runs of ink in each, to click a button where it is drawn
and to measure whether a label is drawn whole; and where a rig's vertices are, to project them.
"""

import numpy as np

INK = 110  # a text pixel's brightest channel, over the panels' dark backgrounds (inactive text too)
GAP = 6  # pixels of no ink that end a run


def ink_lines(pixels, x0, x1, y0, y1, ink=INK, white=False):
    """The lines of text in a part of the screen (pixels (height, width, 3), y down): (top, bottom,
    [(left, right) of each run of ink]) from the top down, in screen pixels, inclusive. Ink is a
    pixel whose brightest channel passes ``ink``, or with ``white`` its dimmest (light text on a
    coloured field: a keyed value's)."""
    x0, x1, y0, y1 = (int(round(v)) for v in (x0, x1, y0, y1))
    part = pixels[y0:y1, x0:x1]
    lit = (part.min(axis=2) if white else part.max(axis=2)) > ink
    rows = np.flatnonzero(lit.any(axis=1))
    lines = []
    for run in np.split(rows, np.flatnonzero(np.diff(rows) > 1) + 1) if len(rows) else []:
        columns = np.flatnonzero(lit[run[0] : run[-1] + 1].any(axis=0))
        pieces = np.split(columns, np.flatnonzero(np.diff(columns) > GAP) + 1)
        lines.append((int(run[0] + y0), int(run[-1] + y0), [(int(p[0] + x0), int(p[-1] + x0)) for p in pieces]))
    return lines


def find_run(lines, width, tolerance=3, after=None):
    """(top, bottom, (left, right)) of the first run of ink ``width`` pixels wide (to ``tolerance``);
    with ``after`` (pixels), only one that follows a run at most that wide (a panel's header: its
    triangle, then its title). None if there is none."""
    for top, bottom, runs in lines:
        for n, (left, right) in enumerate(runs):
            if abs(right - left + 1 - width) > tolerance:
                continue
            if after is None or (n and runs[n - 1][1] - runs[n - 1][0] + 1 <= after):
                return top, bottom, (left, right)
    return None


def rig_points(root, depsgraph):
    """Every evaluated vertex of a rig's meshes (the root and its descendants), in the world (n, 3)."""
    points = [np.empty((0, 3))]
    for obj in (root, *root.children_recursive):
        if obj.type == "MESH":
            evaluated = obj.evaluated_get(depsgraph)
            local = np.empty(3 * len(evaluated.data.vertices))
            evaluated.data.vertices.foreach_get("co", local)
            matrix = np.array(evaluated.matrix_world)
            points.append(local.reshape(-1, 3) @ matrix[:3, :3].T + matrix[:3, 3])
    return np.concatenate(points)
