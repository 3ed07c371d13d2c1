"""The Blender add-on: properties, the frame handlers, operators and the N-panel.

The layers, each a package whose docstring says what it may import: ``safe_write`` (outputs
that never lie) on the ground floor; ``core`` (the paper's mathematics) and ``presentation``
(how it is shown), both pure numpy; ``blender`` (small bpy helpers); ``kinds`` (the driven
objects); ``handlers``, ``properties`` and ``timeline``; ``exports`` (web pages);
``pipeline`` (the lesson renderer); ``ui`` on top. Nothing here imports bpy until ``register()``, so ``qd_addon.core``
imports anywhere.
"""


def _classes():
    from . import properties
    from .exports import web_export
    from .ui import follow, interactive, operators, panel

    return (
        properties.CLASSES
        + operators.CLASSES
        + interactive.CLASSES
        + panel.CLASSES
        + follow.CLASSES
        + web_export.CLASSES
    )


def _menus():
    """(Blender menu, the function that draws qd's entries in it)."""
    import bpy

    from .exports import web_export
    from .ui import follow, operators

    return (
        (bpy.types.VIEW3D_MT_add, operators.menu_add),
        (bpy.types.VIEW3D_MT_view, operators.menu_view),
        (bpy.types.GRAPH_MT_channel, follow.menu_channel),
        (bpy.types.TOPBAR_MT_file_export, web_export.menu_export),
    )


def register():
    import bpy

    from . import handlers, properties
    from .ui import follow, overlay

    for cls in _classes():
        bpy.utils.register_class(cls)
    properties.register()
    follow.register()
    handlers.register()
    overlay.register()
    for menu, draw in _menus():
        menu.append(draw)


def unregister():
    import bpy

    from . import handlers, properties
    from .ui import follow, overlay

    for menu, draw in reversed(_menus()):
        menu.remove(draw)
    overlay.unregister()
    handlers.unregister()
    follow.unregister()
    properties.unregister()
    for cls in reversed(_classes()):
        bpy.utils.unregister_class(cls)
