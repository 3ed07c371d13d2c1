"""The captions burnt into the movies: one typeset text a cue, shown only during its cue.

Each cue of the preset's captions (``presentation.captions``: milliseconds from the movie's first frame)
becomes a glyph text (``glyphs``) centred at the top of the frame, its visibility keyed on the
frames the cue covers, so a baked .blend carries the captions as they are. A deformation's
parameters (the Dirac belts' t and s) are shown the same way, at the readout's place.
"""

from ..blender import animation
from ..presentation import typeset
from . import glyphs, viewpoint


def frames_of(cue, fps, first_frame=1):
    """The scene frames a cue covers: from its start up to (not including) its end."""
    start, end = (round(milliseconds * fps / 1000) for milliseconds in (cue.start, cue.end))
    return set(range(first_frame + start, first_frame + end))


def add(scene, camera, cues, material, height=typeset.CAPTION_HEIGHT, top=0.9):
    """A caption text for each cue, pinned to the camera's view at the top of the frame, the
    first line's baseline at ``top`` and its em ``height`` of the frame's height, its lines
    wrapped inside the frame's margins (``typeset.wrap``); the texts."""
    frames = list(range(scene.frame_start, scene.frame_end + 1))
    line_width = typeset.caption_width((scene.render.resolution_x, scene.render.resolution_y), height)
    texts = []
    for number, cue in enumerate(cues):
        wrapped = "\n".join(typeset.wrap(cue.text, line_width))
        obj = glyphs.make_text(f"QD Caption {number:03d}", typeset.layout(wrapped, "center"), material)
        scene.collection.objects.link(obj)
        obj["qd_caption"] = cue.text
        viewpoint.pin_to_view(obj, scene, camera, 0.5, top, height)
        animation.key_shown(obj, frames_of(cue, scene.render.fps / scene.render.fps_base, scene.frame_start), frames)
        texts.append(obj)
    return texts


def add_values(scene, camera, cues, material, height, x, y):
    """A one-line text for each cue of a deformation's parameters ("t = 0.4"), pinned to the
    camera's view with its baseline's left end at (x, y) of the frame and its em ``height`` of
    the frame's height (the readout's place), shown only during its cue; the texts."""
    frames = list(range(scene.frame_start, scene.frame_end + 1))
    texts = []
    for number, cue in enumerate(cues):
        obj = glyphs.make_text(f"QD Value {number:03d}", typeset.layout(cue.text), material)
        scene.collection.objects.link(obj)
        obj["qd_value"] = cue.text
        viewpoint.pin_to_view(obj, scene, camera, x, y, height)
        animation.key_shown(obj, frames_of(cue, scene.render.fps / scene.render.fps_base, scene.frame_start), frames)
        texts.append(obj)
    return texts
