"""Registration: register, unregister and register again in one process, leaving nothing behind."""

import bpy

import qd_addon
from qd_addon import follow_updates, handlers, properties
from qd_addon.ui import interactive, operators, overlay, panel, render_lesson

CLASSES = properties.CLASSES + operators.CLASSES + interactive.CLASSES + panel.CLASSES + render_lesson.CLASSES
CLASS_NAMES = [cls.__name__ for cls in CLASSES]


def our_handlers():
    """The add-on's functions in Blender's handler lists that it uses (each list counted once)."""
    lists = {id(registered_list): registered_list for registered_list, _ in handlers.HANDLERS}.values()
    modules = {handlers.__name__, follow_updates.__name__}
    return [h for registered_list in lists for h in registered_list if getattr(h, "__module__", "") in modules]


def registered():
    return {
        "classes": [cls.__name__ for cls in CLASSES if cls.is_registered],
        "property": hasattr(bpy.types.Object, "qd"),
        "handlers": len(our_handlers()),
        "menu": operators.menu_add in bpy.types.VIEW3D_MT_add._dyn_ui_initialize(),
        "render_menu": render_lesson.menu_render in bpy.types.TOPBAR_MT_render._dyn_ui_initialize(),
        "command": len(qd_addon._commands),  # blender --command qd
        "operators": hasattr(bpy.ops.qd, "multiply") and "multiply" in dir(bpy.ops.qd),
        "overlay": overlay._state["handle"] is not None,
    }


def test_register_unregister_register():
    on = registered()
    assert on == {
        "classes": CLASS_NAMES,
        "property": True,
        "handlers": 10,
        "menu": True,
        "render_menu": True,
        "command": 1,
        "operators": True,
        "overlay": True,
    }
    qd_addon.unregister()
    assert registered() == {
        "classes": [],
        "property": False,
        "handlers": 0,
        "menu": False,
        "render_menu": False,
        "command": 0,
        "operators": False,
        "overlay": False,
    }
    qd_addon.register()
    assert registered() == on
    assert bpy.ops.qd.add_demonstrator() == {"FINISHED"}
    assert bpy.ops.qd.multiply(axis="i") == {"FINISHED"}
