"""Presets that reproduce the paper's figures, and the default movie.

A preset adds its demonstrators to the scene, keys their animation with the add-on's own
functions (``qd_addon.timeline``) and says how the camera should look and what the caption
says. A program such as "i j -k" is a preset of its own: one demonstrator running it.
"""

import math
from dataclasses import dataclass, field
from typing import Callable

import bpy
from qd_addon import demonstrator_rig, dirac_rig, materials, timeline
from qd_addon.core import parse_program
from qd_addon.core.binary_groups import solid

from .stage import Look, paper_to_world

LEAD_IN = 12  # frames the first state is held before anything moves
HOLD = 24  # frames the last state is held at the end


@dataclass(frozen=True)
class Preset:
    name: str
    description: str
    build: Callable  # build(scene) -> list of belts, animation keyed from frame 1 + LEAD_IN
    caption: str = ""
    look: Look = field(default_factory=Look)
    best: float = 0.5  # where in its motion (0 to 1) a still shows the preset best


def add(scene, offset=(0.0, 0.0, 0.0), colours=None, turned_over=False, axes=True):
    """A demonstrator whose root sits at ``offset`` (paper coordinates), optionally recoloured,
    turned over (to show the tag's bottom) or without its axes (beside another's)."""
    with bpy.context.temp_override(scene=scene, collection=scene.collection):
        belt = demonstrator_rig.add_demonstrator(bpy.context, location=paper_to_world(offset))
    if not axes:
        belt.qd.show_axes = False
    if colours is not None:
        front, back = colours
        belt.data.materials[0] = materials.material(f"QD Belt Front {front}", front)
        belt.data.materials[1] = materials.material(f"QD Belt Back {back}", back)
    if turned_over:  # the bottom view of figure 1: turned 180 degrees about the belt (k)
        belt.parent.rotation_euler = (math.pi / 2, math.pi, 0.0)
    return belt


def run(scene, belt, action, *arguments):
    """Key ``action`` (a qd_addon.timeline function) on a belt, starting after the lead-in."""
    scene.frame_set(1 + LEAD_IN)
    return action(belt, scene, *arguments)


def holding_720(axis="k"):
    """The action of holding ``axis`` until the tag has turned 720 degrees (section 5.1)."""
    return lambda demonstrator: demonstrator.hold(axis, 4 * math.pi)


def _fig1(scene):
    return [add(scene, (-0.35, 0.0, 0.0)), add(scene, (0.75, 0.0, 0.0), turned_over=True, axes=False)]


FIGURE_2_COLOURS = {"i": ((0.85, 0.15, 0.12, 1), (0.35, 0.1, 0.1, 1)),
                    "j": ((0.2, 0.7, 0.2, 1), (0.1, 0.3, 0.1, 1)),
                    "k": ((0.15, 0.35, 0.9, 1), (0.1, 0.12, 0.35, 1))}


def _fig2(scene):
    belts = []
    for n, (axis, colours) in enumerate(FIGURE_2_COLOURS.items()):
        belt = add(scene, ((n - 1) * 1.3, 0.0, 0.0), colours=colours, axes=n == 0)
        run(scene, belt, timeline.multiply, axis)
        belts.append(belt)
    return belts


def _fig3(scene):
    belt = add(scene)
    run(scene, belt, timeline.run_program, "k k")
    timeline.belt_trick(belt, scene)
    return [belt]


def _program(text):
    def build_program(scene):
        belt = add(scene)
        run(scene, belt, timeline.run_program, text)
        return [belt]

    return build_program


def _hold_k(scene):
    belt = add(scene)
    run(scene, belt, timeline.animate, holding_720())
    return [belt]


def _default(scene):
    belt = add(scene)
    belt.qd.steps_per_frame = 2.0
    run(scene, belt, timeline.run_program, "i j -k")
    scene.frame_set(scene.frame_current + LEAD_IN)
    timeline.animate(belt, scene, holding_720())
    return [belt]


def _solid(name):
    """The solid's highest-order generator applied 2n times: the solid is back after n turns
    (q = -1, the belt twisted a full turn), the belt only after 2n (section 5.2)."""
    def build_solid(scene):
        belt = add(scene)
        belt.qd.tag_shape = name.upper()
        orders = solid(name).generator_orders
        generator = max(orders, key=orders.get)
        scene.frame_set(1 + LEAD_IN)
        for _ in range(2 * orders[generator]):
            timeline.multiply_generator(belt, scene, generator)
        return [belt]

    return build_solid


def _solid_preset(name):
    orders = solid(name).generator_orders
    n = max(orders.values())
    return Preset(name, f"the {name}'s {n}-fold turn {2 * n} times: the solid is back after {n}, the belt "
                        f"after {2 * n} (section 5.2)", _solid(name),
                  caption=f"{name}: back after {n} turns, the belt after {2 * n}", best=0.5)


def _dirac(action, count, inner, **keywords):
    """A Dirac belts rig (section 3) keyed with ``action`` (a ``qd_addon.dirac_rig`` function)
    after the lead-in."""
    def build_dirac(scene):
        with bpy.context.temp_override(scene=scene, collection=scene.collection):
            rig = dirac_rig.add_rig(bpy.context, count=count, inner_shape=inner)
        scene.frame_set(1 + LEAD_IN)
        action(rig, scene, **keywords)
        return []

    return build_dirac


BALL = Look(target=(0.0, 0.0, 0.0), distance=5.0, elevation=0.45, azimuth=0.5, lens=40.0)
WIDE = Look(target=(0.0, -0.1, 0.45), distance=4.6, elevation=0.5, azimuth=0.0, lens=40.0)
PRESETS = {preset.name: preset for preset in (
    Preset("fig1", "the 1 state, top and bottom views (figure 1)", _fig1,
           caption="the 1 state: top and bottom", look=Look(target=(0.0, -0.1, 0.55), distance=3.6, azimuth=0.0),
           best=0.0),
    Preset("fig2", "multiplication by i (red), j (green) and k (blue) (figure 2)", _fig2,
           caption="i, j and k", look=WIDE, best=1.0),
    Preset("fig3", "the belt trick equation k^2 = (-k)^2 (figure 3)", _fig3,
           caption="k\u00b2 = (\u2212k)\u00b2", best=0.91),
    Preset("ijk", "i then j gives k, then -k returns to 1 (section 2.2)", _program("i j -k"),
           caption="i j = k, then k (\u2212k) = 1", best=0.66),
    Preset("hold-k", "holding k: the belt trick at the midway point, untwisted after 720 degrees (section 5.1)",
           _hold_k, caption="holding k"),
    Preset("plate", "the plate trick j^4 = 1 (section 3)", _program("j j j j"), caption="j\u2074 = 1"),
    Preset("default", "the tour: i j -k, then holding k through 720 degrees", _default,
           caption="qd: the quaternion demonstrator", best=0.7),
    *(_solid_preset(name) for name in ("tetrahedron", "cube", "octahedron", "dodecahedron", "icosahedron")),
    Preset("belt-trick", "the belt trick in the hollow ball: B_t, t from 0 to 1 (figure 3, global form)",
           _dirac(dirac_rig.belt_trick, 1, "SPHERE", frames=120), caption="the belt trick, B_t", look=BALL),
    Preset("unfurl", "the unfurling: a 720-degree twist removed without moving either end (figure 5)",
           _dirac(dirac_rig.unfurl, 1, "SPHERE", frames=120), caption="the unfurling", look=BALL, best=0.75),
    Preset("entanglement", "a cube on 8 belts spun through 720 degrees; the belts never tangle",
           _dirac(dirac_rig.spin, 8, "CUBE", frames=240), caption="orientation entanglement: 720\u00b0", look=BALL,
           best=0.35),
)}


def preset_for(program):
    """The preset named ``program``, or a one-demonstrator preset running it; ValueError if neither."""
    if program in PRESETS:
        return PRESETS[program]
    try:
        parse_program(program)
    except ValueError as error:
        raise ValueError(f"--program {program!r} is neither a preset ({', '.join(PRESETS)}) nor a program: {error}") \
            from None
    if not program.split():
        raise ValueError("--program is empty: give a preset name or tokens such as 'i j -k'")
    return Preset("program", f"the program {program}", _program(program), caption=program)


def key_frames(scene, preset):
    """Frames of a built preset's start, its motion's middle, its end and its best still."""
    first, last = 1 + LEAD_IN, scene.frame_end - HOLD
    return {"start": 1, "middle": (first + last) // 2, "end": scene.frame_end,
            "best": max(1, round(first + preset.best * (last - first)))}
