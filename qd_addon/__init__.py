"""The Blender add-on: properties, the geometry driver, operators and the N-panel.

The mathematics lives in ``core`` (pure numpy); the modules beside it are thin Blender glue.
"""

import bpy

from . import driver, operators, overlay, panel, properties

_register_classes, _unregister_classes = bpy.utils.register_classes_factory(
    properties.CLASSES + operators.CLASSES + panel.CLASSES)


def register():
    _register_classes()
    properties.register()
    driver.register()
    overlay.register()
    bpy.types.VIEW3D_MT_add.append(operators.menu_add)


def unregister():
    bpy.types.VIEW3D_MT_add.remove(operators.menu_add)
    overlay.unregister()
    driver.unregister()
    properties.unregister()
    _unregister_classes()
