"""How the mathematics is shown, pure numpy (no bpy): importable and tested anywhere. May import
``qd_addon.core`` and nothing else of qd's.

- ``program``: the program language (moves: i, j, k, reset, trick, hold, pause, captions)
- ``pacing``: a program as frames with rhythm (holds, easing, a regulated belt trick)
- ``captions``: the words of each step, as WebVTT and SRT cues and chapter marks
- ``voicing``: a lesson voiced: its steps' words as spoken, the narration cues a voice's lengths give
- ``typeset``: the readout and captions as placed glyphs (bold i, j, k; true minus; exponents)
- ``readout``: the state as text, as the paper's qd printed it (section 4.1)
- ``morph_keys``: the fewest shape keys that replay a belt's frames within a tolerance
- ``topology``: the faces of the demonstrator's ribbon and of the Dirac belts' grid
- ``eyepoint``: the paper's eyepoint (section 2.2), shared by the viewport and the camera
- ``tag``: the tag's size, one source for its mesh, the pace and the inset
"""
