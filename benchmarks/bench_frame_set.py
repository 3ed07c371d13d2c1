"""Cost of ``scene.frame_set``: the add-on's belt against Geometry Nodes belts of the same shape.

Run: .venv/bin/python -m benchmarks.bench_frame_set   (bpy as a Python module, 4.2 or newer)

Seven scenes of one file, each with the objects below only, are timed side by side in this
one process, at 256 and at 4096 samples along the belt:

* static mesh (baseline): the add-on belt's mesh, still: the cost of ``frame_set`` itself;
* two GN belts: an object whose Geometry Nodes modifier places the ribbon's vertices from a
  vector input w, keyed at every frame with the state that the add-on's belt draws at that
  frame. The node tree evaluates the closed form of ``qd_addon.core.belt`` (its module
  docstring) per vertex, either on a grid of samples x 4 vertices that it makes itself
  ("grid in the tree", 3 quads per sample) or on a copy of the add-on's mesh ("on the qd
  mesh", the same 4 (samples - 1) + 2 faces). Before any timing their evaluated vertices
  are asserted equal to ``ribbon_vertices`` at CHECKED_FRAMES;
* qd demonstrator: a demonstrator as ``qd.add_demonstrator`` makes it (the stand with the
  fixed end and the axes, the belt, the tag with its labels), animated by ``qd.run_program``;
  the add-on's frame-change handler rebuilds the belt's vertices and moves the tag;
* qd belt alone: another such demonstrator with every object but its belt deleted, the
  like of a GN belt;
* the floor (arithmetic only): a third demonstrator that the add-on does not drive (its
  belt's role cleared), moved by a handler that does only what any frame-change handler must:
  read w from the F-curves, compute the ribbon, write the positions and move the tag. No
  scan, no checks, nothing else: what a Python handler cannot go below. Its ratio to GN says
  how far a target below it is out of a handler's reach;
* the writes alone (positions precomputed): the floor with its arithmetic done before the
  timing, every frame's vertices kept in memory. Its handler reads w and writes the positions
  and the tag: what Blender's evaluation of a mesh whose positions change costs a handler,
  the part of a frame that no arithmetic, however quick, removes.

Each pass times every animated frame in order (the state changes on every call), one
``time.perf_counter`` interval per call, and takes the median; the scenes take turns a pass at
a time after a warm-up pass. A time is the median over PASSES passes; a ratio is the median of
the ratios within each pass, whose range is printed beside it. Ratios and targets (the issue's) compare
qd with the faster of the two GN belts. The add-on's handler stays registered throughout:
in the scenes without a belt it finds none.

Measured facts behind the add-on's design (bpy 5.0.1, this 2-core machine), which these
scenes show: every object costs Blender a few microseconds a frame even when nothing about it
changes, and every material about a microsecond (hence the one-mesh tag and stand and the
shared dark material); a text object whose body changes re-evaluates its curve, about 2 ms a
frame (hence the movies' glyph readout); writing vertices through the ``position`` attribute
from float32 is many times faster than ``vertices.foreach_set('co')``, and rebuilding topology
costs milliseconds (hence topology once, positions per frame).
"""

import statistics
import time

import bpy
import numpy as np
from mathutils import Matrix, Quaternion

import qd_addon
from qd_addon.blender import animation, meshes
from qd_addon.core import belt as core_belt
from qd_addon.core import quat
from qd_addon.kinds import demonstrator_rig
from qd_addon.pipeline.cli import end_bpy_module_process

PROGRAM = "i j k k"
SAMPLE_COUNTS = (256, 4096)
PASSES = 7
CHECKED_FRAMES = (100, 250)
TOLERANCE = 1e-5
TARGET_MS = 0.15  # at 256 samples
TARGET_RATIOS = {256: 0.6, 4096: 0.5}  # of GN's time
# Inputs of the GN belt's modifier: (name, socket type, the add-on's setting it copies).
GN_INPUTS = (
    ("w", "NodeSocketVector", "w"),
    ("Samples", "NodeSocketInt", "samples"),
    ("Half Width", "NodeSocketFloat", "half_width"),
    ("Thickness", "NodeSocketFloat", "thickness"),
    ("Length", "NodeSocketFloat", "length"),
)
# Vertex 4k + c is corner c of sample k. On the add-on's mesh the corners are those of
# ribbon_vertices: (+b, +n), (-b, +n), (+b, -n), (-b, -n). Across a grid they go round the
# cross-section instead, so that the grid's quads are the ribbon's: (+b, +n), (-b, +n),
# (-b, -n), (+b, -n), that is the corners 0, 1, 3, 2 of ribbon_vertices.
RIBBON_CORNERS = [0, 1, 2, 3]
HAS_INPUT_PROPERTIES = "properties" in bpy.types.NodesModifier.bl_rna.properties
GRID_CORNERS = [0, 1, 3, 2]


def add_demonstrator(scene):
    """A demonstrator in ``scene``, animated by PROGRAM from frame 1; its belt."""
    bpy.context.window.scene = scene
    scene.frame_set(1)
    bpy.ops.qd.add_demonstrator()
    belt = bpy.context.active_object
    bpy.ops.qd.run_program(program=PROGRAM)
    return belt


class NodeBuilder:
    """Nodes added to a tree, their inputs linked from sockets or set to constants."""

    def __init__(self, tree):
        self.tree = tree

    def node(self, idname, *operands, **settings):
        """A new node, ``settings`` set on it and ``operands`` fed to its inputs in order."""
        node = self.tree.nodes.new(idname)
        for name, value in settings.items():
            setattr(node, name, value)
        self.feed(node.inputs, operands)
        return node

    def feed(self, sockets, operands):
        for socket, operand in zip(sockets, operands):
            if isinstance(operand, bpy.types.NodeSocket):
                self.tree.links.new(operand, socket)
            else:
                socket.default_value = operand

    def math(self, operation, *operands):
        return self.node("ShaderNodeMath", *operands, operation=operation).outputs[0]

    def vector(self, operation, *operands):
        node = self.node("ShaderNodeVectorMath", operation=operation)
        self.feed((node.inputs[0], node.inputs["Scale"]) if operation == "SCALE" else node.inputs, operands)
        return node.outputs["Value" if operation in ("LENGTH", "DOT_PRODUCT") else "Vector"]

    def rodrigues_form(self, u, v, weights):
        """weights[0] v + weights[1] (u x v) + weights[2] (u.v) u: the rows of core.belt."""
        along = self.math("MULTIPLY", self.vector("DOT_PRODUCT", u, v), weights[2])
        terms = (
            self.vector("SCALE", v, weights[0]),
            self.vector("SCALE", self.vector("CROSS_PRODUCT", u, v), weights[1]),
            self.vector("SCALE", u, along),
        )
        return self.vector("ADD", self.vector("ADD", terms[0], terms[1]), terms[2])


def gn_belt_tree(on_mesh):
    """A Geometry Nodes modifier tree that places the belt of state w as ribbon_vertices does.

    On the object's mesh (``on_mesh``: the add-on's ribbon) or on a grid of Samples x 4
    vertices that it makes (3 of the ribbon's 4 quads per sample, no caps), Set Position
    moves vertex 4k + c, corner c of sample k at s = k / (samples - 1), to
    x(s) +- rho b(s) +- (thickness/2) n(s). The spine is the closed form
    x(s) = length (S t0 + C (u x t0) + (s - S) (u.t0) u), and b(s), n(s) are i, j turned by
    s Theta about u (Rodrigues' formula). In single precision 1 - cos is 2 sin^2(s Theta/2);
    Theta is kept above 0 and u is 0 for w = 0, which gives the straight belt.
    """
    tree = bpy.data.node_groups.new("GN Belt", "GeometryNodeTree")
    tree.is_modifier = True
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    if on_mesh:
        tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    for name, socket_type, _ in GN_INPUTS:
        tree.interface.new_socket(name, in_out="INPUT", socket_type=socket_type)
    nodes = NodeBuilder(tree)
    group = tree.nodes.new("NodeGroupInput").outputs
    w, samples, half_width, thickness, length = (group[name] for name, _, _ in GN_INPUTS)
    mesh = group["Geometry"] if on_mesh else nodes.node("GeometryNodeMeshGrid", 1.0, 1.0, samples, 4).outputs[0]

    index = nodes.node("GeometryNodeInputIndex").outputs[0]
    sample = nodes.math("FLOOR", nodes.math("DIVIDE", index, 4.0))
    corner = nodes.math("MULTIPLY_ADD", sample, -4.0, index)
    s = nodes.math("DIVIDE", sample, nodes.math("SUBTRACT", samples, 1.0))
    theta = nodes.math("MAXIMUM", nodes.math("MULTIPLY", nodes.vector("LENGTH", w), 2.0), 1e-12)
    u = nodes.vector("NORMALIZE", w)
    phi = nodes.math("MULTIPLY", s, theta)
    sin, cos = nodes.math("SINE", phi), nodes.math("COSINE", phi)
    half_sin = nodes.math("SINE", nodes.math("MULTIPLY", phi, 0.5))
    one_minus_cos = nodes.math("MULTIPLY", nodes.math("MULTIPLY", half_sin, half_sin), 2.0)
    big_s = nodes.math("DIVIDE", sin, theta)
    spine = nodes.rodrigues_form(
        u, (0.0, 0.0, 1.0), (big_s, nodes.math("DIVIDE", one_minus_cos, theta), nodes.math("SUBTRACT", s, big_s))
    )

    # ribbon_vertices' corners 0 .. 3 have binormal signs +, -, +, - and normal signs +, +, -, -;
    # round the grid, corners 2 and 3 trade places.
    normal_sign = nodes.math("MULTIPLY_ADD", nodes.math("FLOOR", nodes.math("DIVIDE", corner, 2.0)), -2.0, 1.0)
    binormal_sign = nodes.math("MULTIPLY_ADD", nodes.math("MODULO", corner, 2.0), -2.0, 1.0)
    if not on_mesh:
        binormal_sign = nodes.math("MULTIPLY", binormal_sign, normal_sign)
    offset = nodes.node(
        "ShaderNodeCombineXYZ",
        nodes.math("MULTIPLY", binormal_sign, half_width),
        nodes.math("MULTIPLY", normal_sign, nodes.math("MULTIPLY", thickness, 0.5)),
        0.0,
    )
    position = nodes.vector(
        "ADD",
        nodes.vector("SCALE", spine, length),
        nodes.rodrigues_form(u, offset.outputs[0], (cos, sin, one_minus_cos)),
    )

    moved = nodes.node("GeometryNodeSetPosition", mesh, True, position)
    nodes.feed(tree.nodes.new("NodeGroupOutput").inputs, (moved.outputs[0],))
    return tree


class GNBelt:
    """A GN belt alone in a scene of its own, its w keyed at every frame with the add-on belt's state."""

    def __init__(self, name, on_mesh, states):
        self.scene = bpy.data.scenes.new(name)
        self.on_mesh = on_mesh
        self.corners = RIBBON_CORNERS if on_mesh else GRID_CORNERS
        self.obj = bpy.data.objects.new(name, bpy.data.meshes.new(name))
        self.scene.collection.objects.link(self.obj)
        self.modifier = self.obj.modifiers.new("GN Belt", "NODES")
        self.modifier.node_group = gn_belt_tree(on_mesh)
        self.keys = {item.name: item.identifier for item in self.modifier.node_group.interface.items_tree}
        path = self.input_path("w")
        for frame, w in states.items():
            self.set_input("w", w)
            self.obj.keyframe_insert(path, frame=frame)

    def input_path(self, name):
        """The data path, from the object, of the modifier's input ``name``: an RNA property of
        ``modifier.properties.inputs`` where the modifier has them (Blender 5.2 and newer), else
        an ID property of the modifier."""
        modifier, key = f'modifiers["{self.modifier.name}"]', self.keys[name]
        return f"{modifier}.properties.inputs.{key}.value" if HAS_INPUT_PROPERTIES else f'{modifier}["{key}"]'

    def set_input(self, name, value):
        if HAS_INPUT_PROPERTIES:
            getattr(self.modifier.properties.inputs, self.keys[name]).value = value
        else:
            self.modifier[self.keys[name]] = value

    def match(self, belt):
        """Take the add-on belt's settings but w (keyed), and its mesh if the tree works on the object's."""
        for name, _, setting in GN_INPUTS[1:]:
            self.set_input(name, getattr(belt.qd, setting))
        if self.on_mesh:
            self.obj.data = belt.data.copy()
        self.obj.update_tag()

    def check(self, settings, states):
        """Assert that the evaluated vertices are ribbon_vertices at CHECKED_FRAMES; the largest error."""
        errors = []
        for frame in CHECKED_FRAMES:
            self.scene.frame_set(frame)
            evaluated = self.obj.evaluated_get(self.scene.view_layers[0].depsgraph)
            mesh = evaluated.to_mesh()
            positions = np.empty(3 * len(mesh.vertices), dtype=np.float32)
            mesh.vertices.foreach_get("co", positions)
            evaluated.to_mesh_clear()
            expected = core_belt.ribbon_vertices(
                states[frame], settings.samples, settings.half_width, settings.thickness, settings.length
            )
            expected = expected.reshape(-1, 4, 3)[:, self.corners].reshape(-1)
            assert positions.shape == expected.shape, f"{self.scene.name}: {len(positions) // 3} vertices"
            errors.append(float(np.abs(positions - expected).max()))
            assert errors[-1] <= TOLERANCE, f"{self.scene.name} is off by {errors[-1]:.2e} at frame {frame}"
        return max(errors)


def show_still_copy(scene, mesh):
    """Make an object with a copy of ``mesh`` the only object of ``scene``."""
    for obj in list(scene.collection.objects):
        bpy.data.objects.remove(obj)
    scene.collection.objects.link(bpy.data.objects.new("Still Belt", mesh.copy()))


class Floor:
    """A demonstrator that the add-on does not drive, moved by the least a handler must do."""

    def __init__(self, scene):
        self.scene = scene
        self.belt = add_demonstrator(scene)
        self.belt.qd.role = "NONE"  # the add-on's handler passes it by

    def set_samples(self, samples):
        self.belt.qd.samples = samples
        demonstrator_rig.write_belt_topology(self.belt.data, samples)

    def move(self, scene, depsgraph=None):
        if scene != self.scene:
            return
        belt = self.belt
        w = core_belt.as_belt_state(animation.geodesic_at(belt, scene.frame_current))
        vertices = self.vertices(w, scene.frame_current)
        meshes.write_positions(belt.data, vertices)
        free_end = [0.5 * (a + b) for a, b in zip(vertices[-4].tolist(), vertices[-1].tolist())]
        belt.qd.tag.matrix_basis = Matrix.LocRotScale(free_end, Quaternion(quat.exp_of_floats(w)), None)

    def vertices(self, w, frame):
        return demonstrator_rig.ribbon_of(self.belt.qd).vertices(w)


class WritesOnly(Floor):
    """The floor with its arithmetic done beforehand: each frame's vertices looked up, not computed."""

    def __init__(self, scene, states):
        super().__init__(scene)
        self.states = states

    def set_samples(self, samples):
        super().set_samples(samples)
        ribbon = demonstrator_rig.ribbon_of(self.belt.qd)
        self.shapes = {frame: ribbon.vertices(w) for frame, w in self.states.items()}

    def vertices(self, w, frame):
        return self.shapes[frame]


def pass_medians_ms(scenes, frames):
    """{scene name: [median ms of scene.frame_set in each of PASSES passes through ``frames``]}.

    The scenes take turns, a pass at a time, in an order reversed every pass, so that a change
    of machine load hits them alike; each first makes a warm-up pass. (Turns every few frames
    would time each scene from cold caches, which playback, one scene at a time, does not see.)
    """
    medians = {scene.name: [] for scene in scenes}
    for rep in range(PASSES + 1):
        for scene in scenes if rep % 2 else scenes[::-1]:
            times = []
            for frame in frames:
                start = time.perf_counter()
                scene.frame_set(frame)
                times.append(time.perf_counter() - start)
            if rep:
                medians[scene.name].append(1e3 * statistics.median(times))
    return medians


def run():
    qd_addon.register()
    bpy.ops.wm.read_homefile(use_empty=True)
    qd_scene = bpy.context.scene
    qd_scene.name = "qd demonstrator"
    belt = add_demonstrator(qd_scene)
    alone_scene = bpy.data.scenes.new("qd belt alone")
    alone = add_demonstrator(alone_scene)
    for obj in [obj for obj in alone_scene.objects if obj != alone]:
        bpy.data.objects.remove(obj)
    floor = Floor(bpy.data.scenes.new("floor (arithmetic only)"))
    frames = range(1, qd_scene.frame_end + 1)
    states = {frame: core_belt.as_belt_state(animation.geodesic_at(belt, frame)) for frame in frames}
    writes = WritesOnly(bpy.data.scenes.new("writes alone (precomputed)"), states)
    bpy.app.handlers.frame_change_pre.extend((floor.move, writes.move))
    still_scene = bpy.data.scenes.new("static mesh (baseline)")
    gn_belts = [GNBelt("GN belt, grid in the tree", False, states), GNBelt("GN belt, on the qd mesh", True, states)]
    scenes = [still_scene, *(gn.scene for gn in gn_belts), qd_scene, alone_scene, floor.scene, writes.scene]

    columns, gn_error = {}, 0.0
    for samples in SAMPLE_COUNTS:
        belt.qd.samples = alone.qd.samples = samples
        floor.set_samples(samples)
        writes.set_samples(samples)
        show_still_copy(still_scene, belt.data)
        for gn in gn_belts:
            gn.match(belt)
            gn_error = max(gn_error, gn.check(belt.qd, states))
        columns[samples] = pass_medians_ms(scenes, frames)
    passes = {scene.name: {samples: columns[samples][scene.name] for samples in SAMPLE_COUNTS} for scene in scenes}
    report(passes, [gn.scene.name for gn in gn_belts], frames, gn_error)


def report(passes, gn_names, frames, gn_error):
    """Print the medians, the ratios of qd to the faster GN belt, and the targets.

    A time is the median of the passes' medians; a ratio is the median of the ratios within
    each pass (the scenes of a pass run seconds apart), printed with the passes' range.
    """
    print(
        f"scene.frame_set, Blender {bpy.app.version_string}: program {PROGRAM!r}, frames "
        f"{frames[0]}-{frames[-1]}, {PASSES} passes"
    )
    print(
        f"GN belts = ribbon_vertices at frames {', '.join(map(str, CHECKED_FRAMES))}: "
        f"largest error {gn_error:.1e} (tolerance {TOLERANCE:.0e})\n"
    )
    print(f"{'':<38}" + "".join(f"{f'{samples} samples':>22}" for samples in SAMPLE_COUNTS))
    rows = {
        name: {samples: statistics.median(values) for samples, values in times.items()}
        for name, times in passes.items()
    }
    for name, times in rows.items():
        print(f"{name:<38}" + "".join(f"{times[samples]:>19.3f} ms" for samples in SAMPLE_COUNTS))
    ratios = {}
    for name in ("qd demonstrator", "qd belt alone", "floor (arithmetic only)", "writes alone (precomputed)"):
        ratios[name] = {}
        for samples in SAMPLE_COUNTS:
            per_pass = [
                qd / min(gn)
                for qd, *gn in zip(passes[name][samples], *(passes[gn_name][samples] for gn_name in gn_names))
            ]
            ratios[name][samples] = statistics.median(per_pass), min(per_pass), max(per_pass)
    for name, ratio in ratios.items():
        print(
            f"{name + ' / faster GN':<38}"
            + "".join(
                f"{f'{ratio[samples][0]:.2f}x ({ratio[samples][1]:.2f}-{ratio[samples][2]:.2f})':>22}"
                for samples in SAMPLE_COUNTS
            )
        )

    print("\ntargets (issue)")
    for name, ratio in list(ratios.items())[:2]:  # the floor and the writes are measures, not the add-on
        checks = [(f"{name} at 256 samples <= {TARGET_MS} ms", rows[name][256], f"{rows[name][256]:.3f} ms", TARGET_MS)]
        checks += [
            (
                f"{name} / faster GN at {samples} samples <= {limit}x",
                ratio[samples][0],
                f"{ratio[samples][0]:.2f}x",
                limit,
            )
            for samples, limit in TARGET_RATIOS.items()
        ]
        for label, value, shown, limit in checks:
            print(f"  {label:<52} {shown:>10}  {'met' if value <= limit else 'missed'}")


if __name__ == "__main__":
    run()
    end_bpy_module_process(0)
