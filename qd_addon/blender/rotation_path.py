"""The rotation path of an object or pose bone, sampled a frame at a time from Blender's evaluation.

Whatever the rotation mode (quaternion, Euler in any order, axis-angle), the evaluated matrix
is the rotation Blender draws: ``WORLD`` is the object's ``matrix_world`` (parents and
constraints evaluated; for a bone, its armature's world matrix times the evaluated pose
matrix), ``LOCAL`` the rotation channels alone (``matrix_basis``). Scale and shear are
removed before the rotation is read (``Matrix.to_quaternion`` on the normalized 3x3).
"""

import numpy as np

SPACE_ITEMS = (  # for the interface's enums
    ("WORLD", "World", "The rotation in the world: parents and constraints included"),
    ("LOCAL", "Local", "The object's (or bone's) own rotation channels"),
)
SPACES = tuple(name for name, _, _ in SPACE_ITEMS)
MAX_FRAMES = 100_000  # the demonstrator's MAX_STEPS: no path longer than one animation


def owner_matrix(obj, bone_name, space):
    """The evaluated matrix of ``obj`` (or of its pose bone ``bone_name``) in ``space``; KeyError
    for a bone the armature does not have."""
    if bone_name:
        bone = obj.pose.bones[bone_name]
        return bone.matrix_basis.copy() if space == "LOCAL" else obj.matrix_world @ bone.matrix
    return obj.matrix_basis.copy() if space == "LOCAL" else obj.matrix_world.copy()


def rotation(matrix):
    """The unit quaternion (w, x, y, z) of a matrix's rotation, scale removed."""
    return tuple(matrix.to_3x3().normalized().to_quaternion())


def sample(scene, obj, bone_name, space, first, last):
    """The rotations (n, 4) of the owner at frames ``first`` to ``last``, by setting each frame.

    The scene's frame is put back afterwards. ValueError for an unknown space, a bone the
    armature lacks or a range of more than MAX_FRAMES frames.
    """
    if space not in SPACES:
        raise ValueError(f"unknown rotation space {space!r}: expected one of {', '.join(SPACES)}")
    if bone_name and (obj.pose is None or bone_name not in obj.pose.bones):
        raise ValueError(f"{obj.name!r} has no pose bone {bone_name!r}")
    if not 0 <= last - first < MAX_FRAMES:
        raise ValueError(f"the frame range {first} to {last} is empty or longer than {MAX_FRAMES} frames")
    current, subframe = scene.frame_current, scene.frame_subframe
    rotations = []
    try:
        for frame in range(first, last + 1):
            scene.frame_set(frame)
            rotations.append(rotation(owner_matrix(obj, bone_name, space)))
    finally:
        scene.frame_set(current, subframe=subframe)
    return np.array(rotations)
