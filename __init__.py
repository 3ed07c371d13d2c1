"""Quaternion Demonstrator: the extension's entry point.

A lazy shim: Blender calls register() and unregister(); the add-on (``qd_addon``) is imported
only then, so that importing this package (pytest does, from the repository root) costs
nothing and never registers anything twice.
"""


def register():
    from .qd_addon import register as register_addon

    register_addon()


def unregister():
    from .qd_addon import unregister as unregister_addon

    unregister_addon()
