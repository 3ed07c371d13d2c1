"""The Blender add-on: properties, the frame handlers, operators and the N-panel.

The mathematics lives in ``core`` (pure numpy); the modules beside it are thin Blender glue.
Nothing here imports bpy until ``register()``, so ``qd_addon.core`` imports anywhere.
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


def register():
    import bpy

    from . import handlers, properties
    from .exports import web_export
    from .ui import follow, operators, overlay

    for cls in _classes():
        bpy.utils.register_class(cls)
    properties.register()
    follow.register()
    handlers.register()
    overlay.register()
    bpy.types.VIEW3D_MT_add.append(operators.menu_add)
    bpy.types.TOPBAR_MT_file_export.append(web_export.menu_export)


def unregister():
    import bpy

    from . import handlers, properties
    from .exports import web_export
    from .ui import follow, operators, overlay

    bpy.types.TOPBAR_MT_file_export.remove(web_export.menu_export)
    bpy.types.VIEW3D_MT_add.remove(operators.menu_add)
    overlay.unregister()
    handlers.unregister()
    follow.unregister()
    properties.unregister()
    for cls in reversed(_classes()):
        bpy.utils.unregister_class(cls)
