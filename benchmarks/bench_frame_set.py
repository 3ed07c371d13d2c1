"""Cost of ``scene.frame_set``: the add-on's belt against a Geometry Nodes belt of the same shape.

Run: .venv/bin/python benchmarks/bench_frame_set.py   (bpy as a Python module, 4.2 or newer)

Scenes of one file are timed side by side in this one process, at 256 and at 4096 samples
along the belt:

* static mesh: one object with the belt's mesh and nothing animated, the cost of
  ``frame_set`` itself;
* GN belt: one object whose Geometry Nodes modifier builds the ribbon from a vector input w,
  keyed at every frame with the state that the add-on's belt draws at that frame. The node
  tree evaluates the closed form of ``qd_addon.core.belt`` (its module docstring) per vertex
  on a mesh of the add-on's size (4 vertices per sample, 4 (samples - 1) + 2 faces); its
  positions are checked against ``ribbon_vertices`` before anything is timed;
* qd demonstrator: a demonstrator as ``qd.add_demonstrator`` creates it (belt, tag with
  labels, readout, axes), animated by ``qd.run_program``; its frame-change handler rebuilds
  the belt, moves the tag and rewrites the readout;
* qd belt alone: that scene with every object but the belt deleted, the like of the GN belt.

Each figure is the median over ``PASSES`` passes through every animated frame in order (the
state changes on every call), one ``time.perf_counter`` interval per call, after a warm-up
pass; the timed scene is the window's, as in the interface. The add-on's handler stays
registered throughout: in the scenes without a belt it finds none. Targets are the issue's.
"""

import statistics
import sys
import time
from pathlib import Path

import bpy
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import qd_addon  # noqa: E402
from qd_addon import animation  # noqa: E402
from qd_addon.core import belt as core_belt  # noqa: E402

PROGRAM = "i j k k"
SAMPLE_COUNTS = (256, 4096)
PASSES = 3
CHECKED_FRAMES = (100, 250)
TOLERANCE = 1e-5
TARGET_MS = 0.15  # at 256 samples
TARGET_RATIOS = {256: 0.6, 4096: 0.5}  # of GN's time
GN_INPUTS = (("w", "NodeSocketVector"), ("Samples", "NodeSocketInt"), ("Half Width", "NodeSocketFloat"),
             ("Thickness", "NodeSocketFloat"), ("Length", "NodeSocketFloat"))
# The GN belt's vertex 4k + c is corner c of sample k, going round the cross-section so that
# Curve to Mesh makes the ribbon's faces: (+b, +n), (-b, +n), (-b, -n), (+b, -n). These are
# the corners 0, 1, 3, 2 of ribbon_vertices.
GN_CORNERS = [0, 1, 3, 2]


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
        terms = (self.vector("SCALE", v, weights[0]),
                 self.vector("SCALE", self.vector("CROSS_PRODUCT", u, v), weights[1]),
                 self.vector("SCALE", u, along))
        return self.vector("ADD", self.vector("ADD", terms[0], terms[1]), terms[2])


def gn_belt_tree():
    """A Geometry Nodes modifier tree that builds the belt of state w as ribbon_vertices does.

    Topology: Curve to Mesh of a poly line of ``Samples`` points and a closed four-point
    profile, caps filled. Set Position then moves vertex 4k + c (sample k, corner c) to
    x(s) + R(s) (a i + c' j) at s = k / (samples - 1), with x(s) the closed-form spine
    length (S t0 + C (u x t0) + (s - S) (u.t0) u), R(s) the rotation by s Theta about u
    and (a, c') = (+-rho, +-thickness/2) the corner's offset. 1 - cos is computed as
    2 sin^2(s Theta / 2) (single precision); Theta is kept above 0 and u is 0 for w = 0,
    which gives the straight belt.
    """
    tree = bpy.data.node_groups.new("GN Belt", "GeometryNodeTree")
    tree.is_modifier = True
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    for name, socket_type in GN_INPUTS:
        tree.interface.new_socket(name, in_out="INPUT", socket_type=socket_type)
    nodes = NodeBuilder(tree)
    group = tree.nodes.new("NodeGroupInput").outputs
    w, samples, half_width, thickness, length = (group[name] for name, _ in GN_INPUTS)

    line = nodes.node("GeometryNodeMeshToCurve", nodes.node("GeometryNodeMeshLine", samples).outputs[0])
    ribbon = nodes.node("GeometryNodeCurveToMesh", line.outputs[0],
                        nodes.node("GeometryNodeCurvePrimitiveQuadrilateral").outputs[0])
    ribbon.inputs["Fill Caps"].default_value = True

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
    spine = nodes.rodrigues_form(u, (0.0, 0.0, 1.0), (
        big_s, nodes.math("DIVIDE", one_minus_cos, theta), nodes.math("SUBTRACT", s, big_s)))

    # Corners 0 .. 3 have normal signs +, +, -, - and binormal signs +, -, -, +.
    normal_sign = nodes.math("MULTIPLY_ADD", nodes.math("FLOOR", nodes.math("DIVIDE", corner, 2.0)), -2.0, 1.0)
    binormal_sign = nodes.math("MULTIPLY", normal_sign,
                               nodes.math("MULTIPLY_ADD", nodes.math("MODULO", corner, 2.0), -2.0, 1.0))
    offset = nodes.node("ShaderNodeCombineXYZ", nodes.math("MULTIPLY", binormal_sign, half_width),
                        nodes.math("MULTIPLY", normal_sign, nodes.math("MULTIPLY", thickness, 0.5)), 0.0)
    position = nodes.vector("ADD", nodes.vector("SCALE", spine, length),
                            nodes.rodrigues_form(u, offset.outputs[0], (cos, sin, one_minus_cos)))

    moved = nodes.node("GeometryNodeSetPosition", ribbon.outputs[0], True, position)
    nodes.feed(tree.nodes.new("NodeGroupOutput").inputs, (moved.outputs[0],))
    return tree


def add_gn_belt(scene, settings, states):
    """The GN belt in ``scene`` with the add-on belt's settings, w keyed at each frame of ``states``."""
    obj = bpy.data.objects.new("GN Belt", bpy.data.meshes.new("GN Belt"))
    scene.collection.objects.link(obj)
    modifier = obj.modifiers.new("GN Belt", "NODES")
    modifier.node_group = gn_belt_tree()
    key = {item.name: item.identifier for item in modifier.node_group.interface.items_tree}
    modifier[key["Half Width"]] = settings.half_width
    modifier[key["Thickness"]] = settings.thickness
    modifier[key["Length"]] = settings.length
    for frame, w in states.items():
        modifier[key["w"]] = w
        obj.keyframe_insert(f'modifiers["{modifier.name}"]["{key["w"]}"]', frame=frame)
    return obj, key["Samples"]


def evaluated_positions(obj, scene):
    evaluated = obj.evaluated_get(scene.view_layers[0].depsgraph)
    mesh = evaluated.to_mesh()
    positions = np.empty(3 * len(mesh.vertices), dtype=np.float32)
    mesh.vertices.foreach_get("co", positions)
    faces = len(mesh.polygons)
    evaluated.to_mesh_clear()
    return positions.reshape(-1, 3), faces


def check_gn_belt(obj, scene, settings, states):
    """Assert that the GN belt's vertices are ribbon_vertices at CHECKED_FRAMES; the largest error."""
    errors = []
    for frame in CHECKED_FRAMES:
        scene.frame_set(frame)
        positions, faces = evaluated_positions(obj, scene)
        expected = core_belt.ribbon_vertices(states[frame], settings.samples, settings.half_width,
                                             settings.thickness, settings.length)
        expected = expected.reshape(-1, 4, 3)[:, GN_CORNERS].reshape(-1, 3)
        assert positions.shape == expected.shape and faces == 4 * (settings.samples - 1) + 2, \
            f"GN belt has {len(positions)} vertices and {faces} faces at {settings.samples} samples"
        errors.append(float(np.abs(positions - expected).max()))
        assert errors[-1] <= TOLERANCE, f"GN belt is off by {errors[-1]:.2e} at frame {frame}"
    return max(errors)


def median_ms(scene, frames):
    """Median time of scene.frame_set over PASSES passes through ``frames``, after a warm-up pass."""
    bpy.context.window.scene = scene
    for frame in frames:
        scene.frame_set(frame)
    times = []
    for _ in range(PASSES):
        for frame in frames:
            start = time.perf_counter()
            scene.frame_set(frame)
            times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def run():
    qd_addon.register()
    bpy.ops.wm.read_homefile(use_empty=True)
    qd_scene = bpy.context.scene
    qd_scene.frame_set(1)
    bpy.ops.qd.add_demonstrator()
    belt = bpy.context.active_object
    bpy.ops.qd.run_program(program=PROGRAM)
    frames = range(1, qd_scene.frame_end + 1)
    states = {frame: core_belt.as_belt_state(animation.geodesic_at(belt, frame)) for frame in frames}

    gn_scene, static_scene = bpy.data.scenes.new("GN"), bpy.data.scenes.new("Static")
    gn_belt, samples_key = add_gn_belt(gn_scene, belt.qd, states)
    static_mesh = bpy.data.objects.new("Static Belt", None)

    rows = {"static mesh (baseline)": {}, "GN belt": {}, "qd demonstrator": {}, "qd belt alone": {}}
    gn_errors = []
    for samples in SAMPLE_COUNTS:
        belt.qd.samples = samples
        gn_belt.modifiers[0][samples_key] = samples
        gn_belt.update_tag()
        gn_errors.append(check_gn_belt(gn_belt, gn_scene, belt.qd, states))
        if static_mesh.name in static_scene.collection.objects:
            static_scene.collection.objects.unlink(static_mesh)
        static_mesh = bpy.data.objects.new("Static Belt", belt.data.copy())
        static_scene.collection.objects.link(static_mesh)
        rows["static mesh (baseline)"][samples] = median_ms(static_scene, frames)
        rows["GN belt"][samples] = median_ms(gn_scene, frames)
        rows["qd demonstrator"][samples] = median_ms(qd_scene, frames)
    for obj in [obj for obj in qd_scene.objects if obj != belt]:
        bpy.data.objects.remove(obj)
    for samples in SAMPLE_COUNTS:
        belt.qd.samples = samples
        rows["qd belt alone"][samples] = median_ms(qd_scene, frames)
    report(rows, frames, max(gn_errors))


def report(rows, frames, gn_error):
    print(f"scene.frame_set, Blender {bpy.app.version_string}: program {PROGRAM!r}, frames "
          f"{frames[0]}-{frames[-1]}, median of {PASSES * len(frames)} calls per figure")
    print(f"GN belt = ribbon_vertices at frames {', '.join(map(str, CHECKED_FRAMES))} "
          f"(largest error {gn_error:.1e}, tolerance {TOLERANCE:.0e})\n")
    print(f"{'':<28}" + "".join(f"{f'{samples} samples':>16}" for samples in SAMPLE_COUNTS))
    for name, times in rows.items():
        print(f"{name:<28}" + "".join(f"{times[samples]:>13.3f} ms" for samples in SAMPLE_COUNTS))
    gn = rows["GN belt"]
    for name in ("qd demonstrator", "qd belt alone"):
        print(f"{name + ' / GN':<28}" + "".join(f"{rows[name][n] / gn[n]:>15.2f}x" for n in SAMPLE_COUNTS))

    print("\ntargets (issue)")
    for name in ("qd demonstrator", "qd belt alone"):
        times = rows[name]
        checks = [(f"{name} at 256 samples <= {TARGET_MS} ms", times[256], f"{times[256]:.3f} ms", TARGET_MS)]
        checks += [(f"{name} / GN at {n} samples <= {ratio}x", times[n] / gn[n], f"{times[n] / gn[n]:.2f}x", ratio)
                   for n, ratio in TARGET_RATIOS.items()]
        for label, value, shown, limit in checks:
            print(f"  {label:<46} {shown:>10}  {'met' if value <= limit else 'missed'}")


if __name__ == "__main__":
    run()
