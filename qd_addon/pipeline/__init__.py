"""The lesson renderer: scenes built from a program or a preset, rendered as movies, stills,
frames, web pages and render-farm bundles (``render`` is its command: ``scripts/render_movie.py``
in a checkout, ``blender --command qd render`` from the installed extension).

Blender-facing (it needs bpy). May import everything below the interface (``exports``, the
kinds, ``timeline``, the helpers, the presentation, the core, ``safe_write``); only the
interface and the command entries import it, and only when a render is asked for.
"""
