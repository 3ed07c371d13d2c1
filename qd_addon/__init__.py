"""The Blender add-on: properties, the frame handlers, operators and the N-panel.

The layers, each a package whose docstring says what it may import: ``bootstrap`` (this
package imported by its location, for ``blender -b -P``), ``system`` (what the safe writes ask
of Windows and POSIX) and ``safe_write`` (outputs that never lie) on the ground floor; ``core``
(the paper's mathematics) and ``presentation`` (how it is shown), both pure numpy; ``blender``
(small bpy helpers); ``kinds`` (the driven objects); ``follow_updates``; ``handlers``,
``properties`` and ``timeline``; ``exports`` (web pages); ``pipeline`` (the lesson renderer);
``ui`` on top. ``register()`` also registers the command line, ``blender --command qd``
(``pipeline.command``). Nothing here imports bpy until ``register()``, so ``qd_addon.core``
imports anywhere.
"""


def _classes():
    """The interface's classes, registered in this order; the settings' classes
    (``properties.CLASSES``) are registered by ``properties.register()``, which the pipeline also
    calls where the add-on is not enabled (``pipeline.scene.ensure_registered``)."""
    from .exports import web_export
    from .ui import follow_panel, interactive, operators, panel, render_lesson

    return (
        operators.CLASSES
        + interactive.CLASSES
        + panel.CLASSES
        + render_lesson.CLASSES
        + follow_panel.CLASSES
        + web_export.CLASSES
    )


def _menus():
    """(Blender menu, the function that draws qd's entries in it)."""
    import bpy

    from .exports import web_export
    from .ui import follow_panel, operators, render_lesson

    return (
        (bpy.types.VIEW3D_MT_add, operators.menu_add),
        (bpy.types.VIEW3D_MT_view, operators.menu_view),
        (bpy.types.GRAPH_MT_channel, follow_panel.menu_channel),
        (bpy.types.TOPBAR_MT_file_export, web_export.menu_export),
        (bpy.types.TOPBAR_MT_render, render_lesson.menu_render),
    )


_commands = []  # the handle of `blender --command qd`, while registered


def _command(argv):
    """`blender --command qd ...`: the extension's command line (pipeline.command), imported when run."""
    from .pipeline import command

    return command.execute(argv)


def register():
    import bpy

    from . import handlers, properties
    from .ui import follow_panel, overlay

    properties.register()
    for cls in _classes():
        bpy.utils.register_class(cls)
    follow_panel.register()
    handlers.register()
    overlay.register()
    for menu, draw in _menus():
        menu.append(draw)
    if hasattr(bpy.utils, "register_cli_command"):  # Blender's command line for extensions (4.2 and newer)
        _commands.append(bpy.utils.register_cli_command("qd", _command))


def unregister():
    import bpy

    from . import handlers, properties
    from .ui import follow_panel, overlay

    while _commands:
        bpy.utils.unregister_cli_command(_commands.pop())
    for menu, draw in reversed(_menus()):
        menu.remove(draw)
    overlay.unregister()
    handlers.unregister()
    follow_panel.unregister()
    for cls in reversed(_classes()):
        bpy.utils.unregister_class(cls)
    properties.unregister()
