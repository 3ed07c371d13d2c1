"""Finding the parts of what the add-on builds: a demonstrator's belt and tag, a Dirac rig,
the objects of a role in a scene. ``obj.qd.role`` is the one record of what an object is;
the parent hierarchy, which survives duplication, ties the parts together."""

from . import roles


def children_by_role(obj):
    """{role: child} of an object's children."""
    return {child.qd.role: child for child in obj.children}


def find_belt(obj):
    """The belt of the demonstrator that ``obj`` belongs to (itself, an ancestor's or a child's)."""
    while obj is not None and obj.qd.role != roles.BELT:
        belt = next((child for child in obj.children if child.qd.role == roles.BELT), None)
        if belt is not None:
            return belt
        obj = obj.parent
    return obj


def find_rig(obj):
    """The Dirac rig that ``obj`` belongs to (itself or an ancestor)."""
    while obj is not None and obj.qd.role != roles.DIRAC_RIG:
        obj = obj.parent
    return obj


def tag_of(belt):
    """A belt's tag, through its pointer, found again among the belt's children if stale.

    The pointer makes the per-frame look-up cheap.
    """
    tag = belt.qd.tag
    if tag is None or tag.parent != belt:
        tag = next((child for child in belt.children if child.qd.role == roles.TAG), None)
        if tag is not None:
            belt.qd.tag = tag
    return tag


def by_role(scene, wanted):
    """{role: objects} of the scene's objects with one of the roles ``wanted`` (one pass over its objects)."""
    found = {role: [] for role in wanted}
    for obj in scene.objects:
        objects = found.get(obj.qd.role)
        if objects is not None:
            objects.append(obj)
    return found


def belts(scene):
    """The scene's demonstrator belts."""
    return by_role(scene, (roles.BELT,))[roles.BELT]
