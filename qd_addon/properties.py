"""The demonstrator's state and settings, stored on its objects as ``obj.qd``.

The belt object carries the state: ``w`` (the geodesic from 1 to q, exponential coordinates
with |w| <= pi) and ``q`` (the tag's quaternion, e^w), both keyframable, and the settings
of its belt and regulation. ``role`` is the one record of what an object is: a demonstrator's
belt, tag or stand, a Dirac rig or one of its parts, a paths display, a rotation ball (its
items, each kind's own, carry the number that files store).
"""

import bpy
from bpy.props import (
    BoolProperty,
    EnumProperty,
    FloatProperty,
    FloatVectorProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)

from . import kinds
from .blender import belt_frame, roles, rotation_path
from .kinds import demonstrator_rig, dirac_rig
from .presentation import pacing

_PACE = pacing.Pace()  # the durations' defaults: a class's pace


def _seconds(name, default, description, minimum=0.1):
    """A duration of the pace, in seconds, up to a minute."""
    return FloatProperty(
        name=name, default=default, min=minimum, max=60.0, unit="TIME_ABSOLUTE", description=description
    )


ROLES = tuple(  # obj.qd.role's items, by the number files store: the kinds' (``kinds.Kind``) and two generic ones
    sorted(
        (
            (roles.NONE, "None", "Not part of a quaternion demonstrator", 0),
            (roles.PART, "Part", "Another part: the sphere of the quaternion paths and its labels", 4),
            *belt_frame.ROLES,
            *(item for kind in kinds.all_kinds() for item in kind.ROLES),
        ),
        key=lambda item: item[3],
    )
)


def _state_edited(settings, context):
    demonstrator_rig.state_edited(settings.id_data, changed="w")


def _quaternion_edited(settings, context):
    demonstrator_rig.state_edited(settings.id_data, changed="q")


def _refreshed(*builders, rebuild=False):
    """An update callback that rebuilds parts (``demonstrator_rig.build_tag``, ``build_stand``)
    and refreshes the belt (``demonstrator_rig.rebuild``, its topology too, if ``rebuild``)."""

    def update(settings, context):
        if settings.id_data.qd.role != demonstrator_rig.ROLE:
            return
        for build in builders:
            build(settings.id_data)
        (demonstrator_rig.rebuild if rebuild else demonstrator_rig.refresh)(settings.id_data)

    return update


_shape_edited = _refreshed(rebuild=True)
_look_edited = _refreshed()
_tag_edited = _refreshed(demonstrator_rig.build_tag)
_stand_edited = _refreshed(demonstrator_rig.build_stand)
_width_edited = _refreshed(demonstrator_rig.build_tag, demonstrator_rig.build_stand)
_frame_edited = _refreshed(belt_frame.build)


class QD_ObjectSettings(bpy.types.PropertyGroup):
    role: EnumProperty(name="Role", items=ROLES, default=roles.NONE)
    tag: PointerProperty(name="Tag", type=bpy.types.Object, description="The belt's tag (found again if stale)")
    paths_source: PointerProperty(
        name="Source", type=bpy.types.Object, description="The belt or Dirac rig whose quaternion paths are shown"
    )

    ball_source: PointerProperty(
        name="Source", type=bpy.types.Object, description="The belt whose tag's rotations the rotation ball shows"
    )
    follow_source: PointerProperty(
        name="Follows", type=bpy.types.Object, description="The object whose rotation a follower's belt follows"
    )
    follow_bone: StringProperty(name="Bone", description="The pose bone a follower follows (empty: the object)")
    follow_space: EnumProperty(name="Rotation", default="WORLD", items=rotation_path.SPACE_ITEMS)

    w: FloatVectorProperty(
        name="Geodesic w",
        size=3,
        subtype="XYZ",
        default=(0.0, 0.0, 0.0),
        precision=3,  # as the readout prints it
        update=_state_edited,
        description="The belt's geodesic from 1 to q in exponential coordinates (q = e^w, |w| <= pi)",
    )
    q: FloatVectorProperty(
        name="Quaternion q",
        size=4,
        precision=3,
        subtype="QUATERNION",
        default=(1.0, 0.0, 0.0, 0.0),
        update=_quaternion_edited,
        description="The tag's unit quaternion (w, x, y, z) = r + xi + yj + zk; editing it takes the shortest belt",
    )

    samples: IntProperty(
        name="Samples",
        default=256,
        min=2,
        soft_max=4096,
        max=65536,
        update=_shape_edited,
        description="Samples along the belt (the paper's qd used 256)",
    )
    half_width: FloatProperty(
        name="Half Width",
        default=0.06,
        min=0.001,
        soft_max=0.5,
        max=5.0,
        unit="LENGTH",
        update=_width_edited,
        description="Half the belt's width, rho",
    )
    length: FloatProperty(
        name="Length",
        default=1.0,
        min=0.01,
        soft_max=10.0,
        max=100.0,
        unit="LENGTH",
        update=_look_edited,
        description="The belt's length",
    )
    thickness: FloatProperty(
        name="Thickness",
        default=0.008,
        min=0.0001,
        soft_max=0.05,
        max=1.0,
        unit="LENGTH",
        update=_width_edited,
        description="The belt's thickness",
    )
    spine_method: EnumProperty(
        name="Spine",
        default="exact",
        update=_look_edited,
        items=(
            ("exact", "Exact", "Integrate the spine (eq. 14) in closed form"),
            ("euler", "Euler", "The paper's Euler sum of eq. 14 (section 5.1)"),
        ),
    )

    epsilon: FloatProperty(
        name="Epsilon",
        default=0.02,
        min=0.0005,
        max=0.5,
        precision=4,
        description="The step of eq. 12 in radians (a step turns the tag by 2 epsilon)",
    )
    s_max: FloatProperty(
        name="s max",
        default=0.1,
        min=0.005,
        max=1.0,
        precision=3,
        description="The largest swing of the belt's geodesic per step (eq. 17)",
    )
    belt_trick: EnumProperty(
        name="Belt Trick",
        default="automatic",
        items=(
            ("automatic", "Automatic", "Regulated automatic belt tricks (section 4.3, second remedy)"),
            ("explicit", "Explicit", "Steer the tag to -1 and perform the belt trick there (first remedy)"),
        ),
    )
    multiply_seconds: _seconds(
        "Turn Time",
        _PACE.multiply_seconds,
        "Seconds for each half turn of the tag (a multiplication by i, j or k), eased in and out",
    )
    hold_seconds: _seconds("Hold Time", _PACE.hold_seconds, "Seconds the state reached is held after each move", 0.0)
    trick_seconds: _seconds(
        "Belt Trick Time",
        _PACE.trick_seconds,
        "The shortest a belt trick may last; it is also never faster than three times the tag's speed in a turn",
    )
    reset_seconds: _seconds(
        "Reset Time",
        _PACE.reset_seconds,
        "The shortest a reset may last; it never turns the tag faster than a multiplication",
    )

    tag_shape: EnumProperty(
        name="Tag",
        default="TAG",
        update=_tag_edited,
        description="What the belt carries: the labelled tag of figure 1, or a regular solid (section 5.2)",
        items=(
            ("TAG", "Tag", "The rectangular tag, its symmetries the quaternion group (eq. 20)"),
            ("TETRAHEDRON", "Tetrahedron", "The binary tetrahedral group, 24 elements"),
            ("CUBE", "Cube", "The binary octahedral group, 48 elements"),
            ("OCTAHEDRON", "Octahedron", "The binary octahedral group, 48 elements"),
            ("DODECAHEDRON", "Dodecahedron", "The binary icosahedral group, 120 elements"),
            ("ICOSAHEDRON", "Icosahedron", "The binary icosahedral group, 120 elements"),
        ),
    )
    show_axes: BoolProperty(
        name="Show Axes",
        default=True,
        update=_stand_edited,
        description="Show the i, j, k axes beside the fixed end (part of the root's mesh)",
    )
    show_frame: BoolProperty(
        name="Show Frame",
        default=False,
        update=_frame_edited,
        description="Draw the belt's frame along its spine (figure 8): the tangent t (blue, "
        "k at the fixed end), the binormal b (red, i) and the normal n (green, j)",
    )
    show_readout: BoolProperty(
        name="Show Quaternion",
        default=True,
        update=_look_edited,
        description="Show the current quaternion as text in the viewport (beside the "
        "demonstrator) and in renders (the render stamp's note)",
    )
    readout_angles: EnumProperty(
        name="Readout Angles",
        default="radians",
        update=_look_edited,
        description="How the readout writes the exponent of q = e^((theta/2)u)",
        items=(
            ("radians", "Radians", "theta/2 in radians, multiples of pi as such: e^((pi/2)k) for k"),
            ("degrees", "Degrees", "theta in degrees: e^((180.0\u00b0/2)(+0.000i + 0.000j + 1.000k)) for k"),
        ),
    )
    program: StringProperty(
        name="Program",
        default="i j -k",
        description="Tokens separated by spaces: i, j, k, -i, -j, -k, reset, trick, "
        'pause or pause:SECONDS, hold:AXIS:DEGREES (such as hold:k:720); "caption" before a move, '
        '="caption" after it for the state it reaches (at most two lines at the render size)',
    )
    record: BoolProperty(
        name="Record", default=True, description="Interactive mode keyframes what is done, a step per frame"
    )


def _rig_edited(settings, context):
    if settings.id_data.qd.role == dirac_rig.ROLE:
        dirac_rig.refresh(settings.id_data)


def _rig_shape_edited(settings, context):
    if settings.half_width >= settings.r0:
        settings.half_width = 0.5 * settings.r0
    if settings.id_data.qd.role == dirac_rig.ROLE:
        dirac_rig.rebuild(settings.id_data)


class QD_DiracSettings(bpy.types.PropertyGroup):
    """A Dirac belts rig (section 3): belts between an inner and an outer sphere."""

    mode: EnumProperty(
        name="Deformation",
        default="unfurl",
        update=_rig_edited,
        items=(
            ("trick", "Belt Trick", "B_t (eq. 10): a 360-degree twist turned into the opposite one"),
            ("unfurl", "Unfurling", "B_{s,t} (eq. 11): s turns the inner sphere 720 degrees, t unfurls"),
            ("spin", "Spin", "s and t together: the inner object spins 720 degrees, the belts never tangle"),
        ),
    )
    s: FloatProperty(
        name="s",
        default=-1.0,
        min=-1.0,
        max=1.0,
        update=_rig_edited,
        description="The twist parameter of the unfurling (eq. 11): -1 untwisted, 1 a 720-degree twist",
    )
    t: FloatProperty(
        name="t", default=0.0, min=0.0, max=1.0, update=_rig_edited, description="The belt trick's time (eq. 9-10)"
    )
    count: IntProperty(name="Belts", default=8, min=1, max=64, update=_rig_shape_edited)
    r0: FloatProperty(
        name="Inner Radius",
        default=0.3,
        min=0.05,
        max=0.9,
        update=_rig_shape_edited,
        description="r0, the radius of the inner sphere (the outer one is 1)",
    )
    half_width: FloatProperty(name="Half Width", default=0.05, min=0.005, max=0.4, update=_rig_shape_edited)
    radial: IntProperty(
        name="Subdivisions",
        default=48,
        min=2,
        max=512,
        update=_rig_shape_edited,
        description="Vertices along each belt",
    )
    across: IntProperty(
        name="Across", default=4, min=2, max=32, update=_rig_shape_edited, description="Vertices across each belt"
    )


CLASSES = (QD_ObjectSettings, QD_DiracSettings)


def register():
    """The settings' classes and ``obj.qd``, ``obj.qd_dirac``; a class registered already is left
    as it is (the add-on and the pipeline, which registers what its scenes need where the add-on
    is not enabled, both call this)."""
    for cls in CLASSES:
        if not cls.is_registered:
            bpy.utils.register_class(cls)
    bpy.types.Object.qd = bpy.props.PointerProperty(type=QD_ObjectSettings)
    bpy.types.Object.qd_dirac = bpy.props.PointerProperty(type=QD_DiracSettings)


def unregister():
    del bpy.types.Object.qd_dirac
    del bpy.types.Object.qd
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
