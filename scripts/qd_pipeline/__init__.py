"""The render pipeline behind scripts/render_movie.py: stage, presets, farm baking.

Blender-facing (it needs bpy) but not part of the extension: it builds demonstrator scenes
with the add-on's own functions and renders them from the command line.
"""
