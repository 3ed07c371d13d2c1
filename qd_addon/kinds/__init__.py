"""The kinds of scene object qd drives, each a module with the interface of ``Kind``, refreshed
in the order of ``all_kinds()``. May import ``qd_addon.blender``, the core and the presentation;
never the handlers, the interface or the exports.

- ``demonstrator_rig``: the stand, belt and tag of figure 1
- ``follower``: a demonstrator fed an animator's object's rotation (``follower.attach``)
- ``dirac_rig``: Dirac belts in the hollow ball
- ``paths_display``: quaternion paths on a sphere in the viewport
- ``ball_display``: the rotation ball: the tag's rotations in the ball of radius pi

The belt's frame arrows (figure 8), which a demonstrator draws, are ``blender.belt_frame``.
"""

from typing import Protocol, runtime_checkable


@runtime_checkable
class Kind(Protocol):
    """What the handlers and the bake loop over: a module for one kind of driven object.

    ``ROLE`` is the value of ``obj.qd.role`` that marks such an object (from ``blender.roles``);
    ``ROLES`` the items of that property for the roles of its objects, its own and its parts'
    ((identifier, name, description, the number files store), ``properties.ROLES``); ``written(obj)`` the
    objects whose mesh (or curve) ``refresh`` writes, which decide the Edit Mode rule
    (``being_edited``); ``STAMPED`` whether its state is a belt's w, read out in the render stamp
    (``blender.stamp``); ``refresh(obj, frame)`` brings the object to its keyed state at ``frame``
    (the properties' state for None) and returns that state; ``bake_targets(obj)`` is
    ``(shapes, transforms)``: the objects whose mesh changes and those that only move;
    ``shape_state(obj, frame)`` is what the shapes are drawn from at ``frame``, hashable (equal
    states draw equal shapes), and ``mesh_shapes(obj, state)`` the vertices ``refresh`` writes
    for it into each mesh among the shapes, ``{object: (v, 3) float32}``, computed without
    writing anything or setting a frame.
    """

    ROLE: str
    ROLES: tuple
    STAMPED: bool

    def refresh(self, obj, frame=None): ...

    def written(self, obj) -> list: ...

    def bake_targets(self, obj) -> tuple[list, list]: ...

    def shape_state(self, obj, frame): ...

    def mesh_shapes(self, obj, state) -> dict: ...


def being_edited(kind, obj) -> bool:
    """The Edit Mode rule: an object is not refreshed while it, or an object whose data its
    refresh writes (``kind.written(obj)``), is in Edit Mode: the mesh is then the edit copy,
    which Blender writes back when Edit Mode ends."""
    return obj.mode == "EDIT" or any(written.mode == "EDIT" for written in kind.written(obj))


def all_kinds() -> tuple[Kind, ...]:
    """The kinds, in the order their objects are refreshed (a demonstrator before the paths
    that may follow it)."""
    from . import ball_display, demonstrator_rig, dirac_rig, follower, paths_display

    return (demonstrator_rig, follower, dirac_rig, paths_display, ball_display)
