"""The paper's mathematics, pure numpy (no bpy): importable anywhere. Imports nothing of qd's
outside this package.

- ``quat``: quaternion algebra in exponential notation (section 2, eq. 1-7)
- ``belt``: the belt's geodesic, frame, spine and ruled surface (section 4.2, eq. 13-14)
- ``demonstrator``: the regulated demonstrator (sections 4.1, 4.3, 5.1, eq. 12, 16-18)
- ``deformations``: the belt trick and the unfurling of the hollow ball (section 3, eq. 8-11, 32)
- ``dirac``: Dirac belts between the inner and the outer sphere (section 3)
- ``paths``: quaternion paths on the S^2 slice of S^3 (figures 4, 6, 7)
- ``binary_groups``: the binary polyhedral groups and their solids (section 5.2, eq. 19-20)
- ``sphere_tracing``: the unfurled belt rendered as an implicit surface (the appendix, eq. 21-32)
- ``lift``: the double cover: a path of rotations lifted to S^3, quaternion flips found and fixed
- ``rotation_ball``: SO(3) as the ball of radius pi, a path's points and its jumps to the antipode (eq. 7)
"""

from . import quat
from .belt import belt_vertices
from .deformations import belt_trick_deformation, unfurling_deformation
from .demonstrator import Demonstrator, State

__all__ = ["quat", "belt_vertices", "Demonstrator", "State", "belt_trick_deformation", "unfurling_deformation"]
