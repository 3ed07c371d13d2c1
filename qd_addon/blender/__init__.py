"""Small Blender helpers with one job each: meshes, materials, objects, F-curves (``animation``),
finding qd's objects (``lookup``), the shipped fonts (``assets``), the render stamp and the
validation of settings. May import bpy, ``qd_addon.core`` and ``qd_addon.presentation``; never
the kinds, the interface or the exports above it.
"""
