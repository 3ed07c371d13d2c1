"""Independent references for the add-on tests: what the belt should be at a frame."""

import bpy
import numpy as np

from qd_addon.core import Demonstrator, State
from qd_addon.core import belt as core_belt
from qd_addon.presentation import pacing
from qd_addon.presentation.program import parse, run_program


def expected_states(program, start=None):
    """The states a program passes through, a step at a time, after the start state (how
    qd 0.1 keyed them: one step a frame)."""
    demonstrator = Demonstrator() if start is None else Demonstrator.from_geodesic(start)
    return [demonstrator.state] + run_program(demonstrator, program)


def paced_states(program, multiply_seconds=1.5, hold_seconds=2.5, trick_seconds=5.0, reset_seconds=1.2):
    """The state at every frame of a program keyed by the add-on's operators from frame 1 in
    the current scene: the core pacing at the scene's frame rate, the add-on's default
    durations, no lead-in. Index n is frame 1 + n."""
    render = bpy.context.scene.render
    pace = pacing.Pace(
        fps=render.fps / render.fps_base,
        multiply_seconds=multiply_seconds,
        hold_seconds=hold_seconds,
        trick_seconds=trick_seconds,
        reset_seconds=reset_seconds,
        lead_in_seconds=0.0,
    )
    line = pacing.schedule(parse(program), pace)
    return [State(q, w) for q, w in zip(line.q, line.w)]


def evaluated_vertices(obj):
    """Vertex positions of the object's evaluated mesh, as Blender's depsgraph sees them."""
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = evaluated.to_mesh()
    positions = np.empty(3 * len(mesh.vertices), dtype=np.float32)
    mesh.vertices.foreach_get("co", positions)
    evaluated.to_mesh_clear()
    return positions.reshape(-1, 3)


def ribbon(settings, w):
    return core_belt.ribbon_vertices(
        w, settings.samples, settings.half_width, settings.thickness, settings.length, settings.spine_method
    )


def label_vertices(tag, label):
    """The world positions of the tag's label ``label``: the vertices of its vertex group."""
    group = tag.vertex_groups[label].index
    mesh = tag.data
    indices = [v.index for v in mesh.vertices if any(g.group == group for g in v.groups)]
    return np.array([tuple(tag.matrix_world @ mesh.vertices[i].co) for i in indices])


def glyph(body, size, font=None, underline=None):
    """A centred text's mesh as Blender tessellates it, in the text's own frame (z = 0): in
    ``font`` (a file; None: Blender's own), underlined at (position, height) if given."""
    curve = bpy.data.curves.new("glyph", type="FONT")
    curve.body, curve.size, curve.align_x, curve.align_y = body, size, "CENTER", "CENTER"
    if font is not None:
        curve.font = bpy.data.fonts.load(font, check_existing=True)
    if underline is not None:
        for character in curve.body_format:
            character.use_underline = True
        curve.underline_position, curve.underline_height = underline
    obj = bpy.data.objects.new("glyph", curve)
    bpy.context.scene.collection.objects.link(obj)
    mesh = bpy.data.meshes.new_from_object(obj.evaluated_get(bpy.context.evaluated_depsgraph_get()))
    vertices = np.array([tuple(v.co) for v in mesh.vertices])
    bpy.data.objects.remove(obj)
    bpy.data.curves.remove(curve)
    bpy.data.meshes.remove(mesh)
    return vertices


class StandInView:
    """A 3D view's region_3d as Blender's viewport has it: a pinhole at ``view_distance`` from
    ``view_location`` along ``view_rotation``'s +z, a ``lens`` mm lens seeing as a camera's on 72 mm across the
    region's longer side (``size``); ``perspective_matrix`` maps the world to clip space."""

    def __init__(self, size, lens=50.0):
        self.size, self.lens = size, lens
        self.view_perspective = "PERSP"

    @property
    def perspective_matrix(self):
        from mathutils import Matrix, Quaternion, Vector

        width, height = self.size
        focal = self.lens / 72 * max(self.size)  # pixels: a viewport's view plane is twice a camera's
        rotation = Quaternion(self.view_rotation)
        eye = Vector(self.view_location) + rotation @ Vector((0, 0, self.view_distance))
        view = (Matrix.Translation(eye) @ rotation.to_matrix().to_4x4()).inverted()
        near = 0.01
        window = Matrix(
            ((2 * focal / width, 0, 0, 0), (0, 2 * focal / height, 0, 0), (0, 0, -1, -2 * near), (0, 0, -1, 0))
        )
        return window @ view


def region(kind, x, y, width, height):
    import types

    return types.SimpleNamespace(type=kind, x=x, y=y, width=width, height=height)


#: The 3D viewport of Blender 5.2.2's startup layout at 1280x720 under Xvfb (UI scale 1.0417), as
#: the real binary reports it: the area, then its regions (header, tool header, toolbar,
#: sidebar open, all over the view with region overlap; the redo panel in the bottom-left corner).
VIEWPORT_AREA = (2, 74, 1048, 619)
VIEWPORT_REGIONS = (
    ("HEADER", 2, 666, 1048, 27),
    ("TOOL_HEADER", 2, 639, 1048, 27),
    ("TOOLS", 2, 74, 58, 565),
    ("UI", 758, 74, 292, 565),
    ("HUD", 62, 78, 172, 26),  # the redo panel, shown after an operator
    ("WINDOW", 2, 74, 1048, 619),
)
UI_SCALE = 1.0416666


class ViewportContext:
    """bpy.context with a stand-in 3D viewport (the real binary's startup layout): what an
    operator run from the viewport, or the viewport's draw handler, sees; anything else is
    bpy.context's own."""

    def __init__(self):
        import types

        regions = [region(*r) for r in VIEWPORT_REGIONS]
        window = regions[-1]
        self.region_data = window.data = StandInView((window.width, window.height))
        overlay = types.SimpleNamespace(show_overlays=True, show_text=True, show_stats=False)  # the startup file's
        self.space_data = types.SimpleNamespace(
            region_3d=self.region_data, lens=50.0, show_gizmo=True, show_gizmo_navigate=True, overlay=overlay
        )
        self.area = types.SimpleNamespace(regions=regions, spaces=types.SimpleNamespace(active=self.space_data))
        self.region = window
        self.preferences = types.SimpleNamespace(system=types.SimpleNamespace(ui_scale=UI_SCALE))

    def __getattr__(self, name):
        return getattr(bpy.context, name)
