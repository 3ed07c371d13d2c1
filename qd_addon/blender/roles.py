"""The roles an object plays, the identifiers of ``obj.qd.role``: each named once, here.

The kinds give each role its name, description and the number files store (their ``ROLES``);
``properties.ROLES`` gathers those items with the two generic roles below. Everything that
reads or sets a role names it by these constants.
"""

NONE = "NONE"  # not qd's, or no longer (a baked copy)
PART = "PART"  # a part with no behaviour of its own: shells, labels, axes

# A quaternion demonstrator (kinds.demonstrator_rig): its stand, its belt (the state) and tag.
ROOT = "ROOT"
BELT = "BELT"
TAG = "TAG"
BELT_FRAME = "BELT_FRAME"  # the frame arrows along a belt (blender.belt_frame)
FOLLOWER = "FOLLOWER"  # a belt following an object's rotation (kinds.follower)

# A Dirac belts rig (kinds.dirac_rig): the rig (the deformation's s and t) and its objects.
DIRAC_RIG = "DIRAC_RIG"
DIRAC_BELTS = "DIRAC_BELTS"
DIRAC_INNER = "DIRAC_INNER"
DIRAC_OUTER = "DIRAC_OUTER"

# The quaternion paths display (kinds.paths_display), its curve and marker.
PATHS = "PATHS"
PATHS_CURVE = "PATHS_CURVE"
PATHS_MARKER = "PATHS_MARKER"

# A rotation ball (kinds.ball_display) and its revealed path and marker.
ROTATION_BALL = "ROTATION_BALL"
BALL_PATH = "BALL_PATH"
BALL_MARKER = "BALL_MARKER"
