"""Labels that fit the sidebar: text measured in the interface's own font and size (blf), wrapped
at spaces to the room a label has, so that none is cut ("Quate…"), and blocks of lines that
keep one height whatever they say, so that the buttons below them hold still."""

import blf

FONT = 0  # blf's default font: the interface's
SIDEBAR_PIXELS = 280  # the sidebar's width at a UI scale of 1 where no region is at hand (the startup file's)
# Pixels at a UI scale of 1 that a label in a box of a sidebar panel has less than the sidebar's
# width: the tab strip, the panel's and the box's margins and the label's own padding. Measured
# in Blender 5.2.2 at a UI scale of 1.0417: in the 292-pixel sidebar a label 224 pixels wide
# fits in a box, one 231 pixels wide is cut; 66 leaves 223.
BOX_INSET = 66
INDENT = "  "  # before a line's continuation


def ui_scale(context):
    """The interface's scale (1 where there is no window, as in the bpy module)."""
    return context.preferences.system.ui_scale or 1.0


def room(context, inset=BOX_INSET):
    """The width in pixels that a label has in a box of a sidebar panel, in ``context``'s region."""
    region = getattr(context, "region", None)
    scale = ui_scale(context)
    width = region.width if region is not None and region.width > 1 else SIDEBAR_PIXELS * scale
    return width - inset * scale


def width(text, scale, points=11.0):
    """The width in pixels of ``text`` in the interface's font at ``points`` (its widgets' size)
    and ``scale``."""
    blf.size(FONT, points * scale)
    return blf.dimensions(FONT, text)[0]


def wrap(text, room_pixels, scale, points=11.0):
    """``text`` in lines no wider than ``room_pixels``, broken at spaces (a word wider than the
    room keeps a line of its own), each continuation indented by INDENT."""
    lines, line = [], ""
    for word in text.split(" "):
        candidate = f"{line} {word}" if line else (INDENT if lines else "") + word
        if line and width(candidate, scale, points) > room_pixels:
            lines.append(line)
            candidate = INDENT + word
        line = candidate
    return lines + [line]


def points_of(context):
    """The interface's widget text size in points."""
    styles = getattr(context.preferences, "ui_styles", None)
    return styles[0].widget.points if styles else 11.0


def draw_lines(layout, context, texts, height=0, room_pixels=None):
    """Each of ``texts`` wrapped to the room (``room``) as labels in ``layout``, then empty labels
    until there are ``height`` lines: a block of one height whatever it says."""
    scale, points = ui_scale(context), points_of(context)
    room_pixels = room(context) if room_pixels is None else room_pixels
    lines = [line for text in texts for line in wrap(text, room_pixels, scale, points)]
    for line in lines + [""] * (height - len(lines)):
        layout.label(text=line)
    return len(lines)
