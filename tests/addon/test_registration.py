"""Registration: register, unregister and register again in one process, leaving nothing behind.

What is registered is read from Blender itself (each class's ``is_registered``, the types
``bpy.types`` lists), against every Blender class qd's modules define (found by walking
``bpy_struct``'s subclasses after importing every module): no list of classes is copied here.
"""

import importlib
import pkgutil

import bpy

import qd_addon
from qd_addon import follow_updates, handlers
from qd_addon.ui import operators, overlay, render_lesson


def qd_classes():
    """Every Blender class (a subclass of ``bpy_struct``: operators, panels, property groups...)
    that a module of qd_addon defines, every module imported."""
    for module in pkgutil.walk_packages(qd_addon.__path__, qd_addon.__name__ + "."):
        importlib.import_module(module.name)
    found, stack = set(), [bpy.types.bpy_struct]
    while stack:  # bounded: Blender's class tree is finite and each class is expanded once
        for subclass in stack.pop().__subclasses__():
            if subclass not in found:
                found.add(subclass)
                stack.append(subclass)
    return {cls for cls in found if cls.__module__.split(".")[0] == qd_addon.__name__}


def qd_types():
    """The names ``bpy.types`` lists for qd (its operators' and panels' idnames)."""
    return {name for name in dir(bpy.types) if name.startswith("QD_")}


def our_handlers():
    """The add-on's functions in Blender's handler lists that it uses (each list counted once)."""
    lists = {id(registered_list): registered_list for registered_list, _ in handlers.HANDLERS}.values()
    modules = {handlers.__name__, follow_updates.__name__}
    return [h for registered_list in lists for h in registered_list if getattr(h, "__module__", "") in modules]


def registered():
    return {
        "classes": sorted(cls.__name__ for cls in qd_classes() if cls.is_registered),
        "types": sorted(qd_types()),
        "object settings": (hasattr(bpy.types.Object, "qd"), hasattr(bpy.types.Object, "qd_dirac")),
        "flips": hasattr(bpy.types.Scene, "qd_flips"),
        "handlers": len(our_handlers()),
        "menu": operators.menu_add in bpy.types.VIEW3D_MT_add._dyn_ui_initialize(),
        "render_menu": render_lesson.menu_render in bpy.types.TOPBAR_MT_render._dyn_ui_initialize(),
        "command": len(qd_addon._commands),  # blender --command qd
        "operators": hasattr(bpy.ops.qd, "multiply") and "multiply" in dir(bpy.ops.qd),
        "overlay": overlay._state["handle"] is not None,
    }


def test_register_unregister_register():
    defined = sorted(cls.__name__ for cls in qd_classes())
    assert {"QD_ObjectSettings", "QD_Flip", "QD_OT_attach_belt", "QD_OT_export_web_twin", "QD_PT_follow"} <= set(
        defined
    )
    on = registered()
    assert on["classes"] == defined  # every class qd defines, the follow and export classes among them
    assert set(on["types"]) <= set(defined) and {"QD_OT_multiply", "QD_PT_demonstrator"} <= set(on["types"])
    assert {key: value for key, value in on.items() if key not in ("classes", "types")} == {
        "object settings": (True, True),
        "flips": True,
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
        "types": [],
        "object settings": (False, False),
        "flips": False,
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
