"""The lesson renderer: scenes built from a program or a preset, rendered as movies, stills,
frames, web pages and render-farm bundles (``render`` is its command: ``scripts/render_movie.py``
in a checkout, ``blender --command qd render`` from the installed extension).

Blender-facing (it needs bpy). May import everything below the interface (``exports``, the
kinds, ``timeline``, the helpers, the presentation, the core, ``safe_write``); only the
interface and the command entries import it, and only when a render is asked for.

- ``render``: the renderer's command: options, exit statuses, what each output needs
- ``cli``: exit statuses, arguments under ``blender -b -P``, shared command pieces
- ``inputs``: what the command reads: regular files, bounded before reading, never an output
- ``scene``: assembling a render scene from the parsed options
- ``presets``: the presets and the tour
- ``viewpoint``: the camera: its look, the orbit, texts pinned to the view
- ``engines``: Workbench, Cycles and EEVEE set up for one picture; lights; world
- ``output``: writing movies, stills, frames and the baked .blend
- ``bake``: farm files: a loop over the kinds' bake targets
- ``holds``: which frames show something new, from the F-curves
- ``farm``: the Open Job Description bundle (--farm-bundle) and the join (--join)
- ``farm_chunk``: a farm's Render step: one chunk of a baked scene, in stock Blender
- ``glyphs``: typeset text in the scene, instanced by Geometry Nodes
- ``readout_glyphs``: the movies' readout
- ``caption_texts``: the captions burnt into the movies
- ``inset``: the tag inset in a corner
- ``ball_inset``: the rotation ball beside the belt (--rotation-ball), pinned to the view
- ``frame_legend``: the legend of --show-frame's arrows
- ``progress``: progress of a long render
- ``regions``: region rendering: a frame rendered only where it changed, over the one before
- ``raster_text``: TrueType glyphs filled in numpy, for the plots
- ``contrast``: WCAG contrast measured in rendered frames
- ``web``: --out x.html: fetch three.js if needed, write the twin
- ``espeak``: eSpeak NG, an offline speech engine, through ctypes in a process of its own
- ``voice``: --voice: the lesson's narration drafted offline, as narration cues and a WAV
- ``command``: ``blender --command qd``: the extension's command line
- ``lesson_options``: Render Lesson's settings as the renderer's options
- ``background``: a lesson rendered by a Blender of its own: its command line, progress, stop
"""
