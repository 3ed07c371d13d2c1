"""Region rendering: a frame renders only the parts of the picture where something changed since
the previous rendered frame, and those are pasted over the previous frame.

The camera holds still while the tag turns, the backdrop is plain and the moving objects are
small, so most of a frame's pixels are the frame before's. What changed is found in the evaluated
scene: each object's matrix_world, evaluated points and materials, and each instance its geometry
nodes make (a readout's glyphs one by one), compared with the previous rendered frame's. Each
changed one's camera-projected bounds, at the previous rendered frame and at this one (what moved
away uncovers pixels too), widened by a margin for the pixel filter, anti-aliasing, soft shadows
and bounced light, is a region; regions that touch are joined, and so are any two that cost less
rendered as one (``OVERHEAD``: a render's fixed cost). Blender renders each through the render
border (the frame kept whole-size, the border's pixels rendered, the rest left empty), and the
border's inside, less a rim where adaptive sampling and the denoiser see only one side of the
edge, is pasted over the previous frame. Cycles' seed is not animated, so the pixels rendered
again carry the same noise.

A frame renders whole when there is no previous frame (a run's or a farm chunk's first), when the
camera, a light or the world changed, and when the regions cost more than ``AREA_LIMIT`` of a
whole frame. The border is set for a render only and restored after it, so it is never saved.

The pure part (projection, boxes, the decision, the compositing) needs no bpy; ``Regions`` is
the thin bpy part.
"""

import contextlib
import hashlib
import math
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

AREA_LIMIT = 0.7  # a larger region renders whole: the part left over no longer pays for the compositing
SHADING_MARGIN = 0.03  # of the frame's height around a changed object: soft shadows and bounced light
# A render's fixed cost, as a fraction of what a whole frame's pixels cost (measured at 1280x720,
# docs/rendering.md): Cycles syncs the scene and builds its BVH, a small part; EEVEE renders its
# shadows and lighting for every sample whatever the border, twice what its pixels cost, so its
# regions are always joined into one. An engine not here (Workbench) renders whole frames.
OVERHEAD = {"CYCLES": 0.01, "BLENDER_EEVEE": 2.0, "BLENDER_EEVEE_NEXT": 2.0}
RIM = 3  # pixels at the rendered region's edge that are not pasted (adaptive sampling, the denoiser)


# -- the pure part ------------------------------------------------------------------------


def screen_box(view_projection, points, size):
    """The pixel box (x0, y0, x1, y1), floats from the frame's bottom left, of world ``points``
    (N x 3) seen through the 4 x 4 ``view_projection`` (camera projection @ world to camera) in a
    frame of ``size`` (width, height); the whole frame if a point lies on or behind the camera's
    plane (its projection is unbounded); None for no points."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if len(points) == 0:
        return None
    clip = np.c_[points, np.ones(len(points))] @ np.asarray(view_projection, dtype=np.float64).T
    width, height = size
    if not (clip[:, 3] > 1e-9).all():
        return (0.0, 0.0, float(width), float(height))
    ndc = clip[:, :2] / clip[:, 3:]
    x = (ndc[:, 0] + 1.0) * 0.5 * width
    y = (ndc[:, 1] + 1.0) * 0.5 * height
    return (float(x.min()), float(y.min()), float(x.max()), float(y.max()))


def union(boxes):
    """The least box holding every box of ``boxes`` (None ones left out); None if there is none."""
    boxes = [box for box in boxes if box is not None]
    if not boxes:
        return None
    x0, y0, x1, y1 = zip(*boxes)
    return (min(x0), min(y0), max(x1), max(y1))


def pixel_region(box, size, margin):
    """The whole pixels (x0, y0, x1, y1), half-open, from the frame's bottom left, that ``box``
    touches, widened by ``margin`` pixels and clipped to the frame; None if none is left."""
    if box is None:
        return None
    width, height = size
    x0 = max(0, math.floor(box[0]) - margin)
    y0 = max(0, math.floor(box[1]) - margin)
    x1 = min(width, math.ceil(box[2]) + margin)
    y1 = min(height, math.ceil(box[3]) + margin)
    return (x0, y0, x1, y1) if x0 < x1 and y0 < y1 else None


def border(region, size):
    """Blender's render border (min_x, max_x, min_y, max_y) for a pixel region: fractions of the
    frame half a pixel inside each edge, so Blender's truncation to whole pixels (a fraction times
    the size, cut towards zero) lands on the region's own pixels."""
    x0, y0, x1, y1 = region
    width, height = size
    return tuple(min(1.0, (at + 0.5) / side) for at, side in ((x0, width), (x1, width), (y0, height), (y1, height)))


@dataclass
class FrameState:
    """What a frame's picture depends on: ``view`` a digest of the camera's projection, the lights
    and the world; ``objects`` {key: (digest of its evaluated state, its screen box or None)} for
    each thing that renders (an object's own geometry, or one instance its geometry nodes make)."""

    view: bytes
    objects: dict = field(default_factory=dict)


def changed_boxes(previous, state):
    """The screen boxes of every thing whose state differs between the FrameStates ``previous``
    and ``state``: its box in both, for what it uncovers and what it covers."""
    boxes = []
    for key in previous.objects.keys() | state.objects.keys():
        before, now = previous.objects.get(key), state.objects.get(key)
        if before is None or now is None or before[0] != now[0]:
            boxes += [found[1] for found in (before, now) if found is not None and found[1] is not None]
    return boxes


def _area(region):
    x0, y0, x1, y1 = region
    return (x1 - x0) * (y1 - y0)


def merged(regions, overhead):
    """Pixel regions to render for the changed ``regions``: any two that overlap or touch joined
    into their box, then any two whose box costs less than rendering them apart, a render costing
    ``overhead`` pixels on top of its own; each pass joins two, so at most len(regions) passes."""
    boxes = np.array(regions, dtype=np.int64).reshape(-1, 4)
    for _ in range(len(boxes)):
        if len(boxes) < 2:
            break
        low = np.minimum(boxes[:, None, :2], boxes[None, :, :2])
        high = np.maximum(boxes[:, None, 2:], boxes[None, :, 2:])
        areas = np.prod(boxes[:, 2:] - boxes[:, :2], axis=1)
        cost = (np.prod(high - low, axis=2) - areas[:, None] - areas[None, :] - overhead).astype(np.float64)
        apart = (boxes[:, None, 0] > boxes[None, :, 2]) | (boxes[None, :, 0] > boxes[:, None, 2])
        apart |= (boxes[:, None, 1] > boxes[None, :, 3]) | (boxes[None, :, 1] > boxes[:, None, 3])
        cost[~apart] = -np.inf
        np.fill_diagonal(cost, np.inf)
        i, j = np.unravel_index(np.argmin(cost), cost.shape)
        if cost[i, j] >= 0:
            break
        joined = np.r_[low[i, j], high[i, j]]
        boxes = np.vstack([np.delete(boxes, [i, j], axis=0), joined])
    return [tuple(int(v) for v in box) for box in boxes]


def covered(regions, size):
    """The fraction of the frame the pixel ``regions`` (none overlapping) cover."""
    return sum(map(_area, regions)) / (size[0] * size[1])


def plan(previous, state, size, margin, overhead=0.0, limit=AREA_LIMIT):
    """How to render the frame of FrameState ``state`` after the rendered one of ``previous``
    (None for none): 'whole', or the pixel regions to render over the previous frame (none if
    nothing shows a change). ``overhead``: a render's fixed cost, as a fraction of the frame's
    pixels; the regions render whole when they cost more than ``limit`` of a whole frame."""
    if previous is None or previous.view != state.view:
        return "whole"
    found = [pixel_region(box, size, margin) for box in changed_boxes(previous, state)]
    regions = merged([region for region in found if region is not None], overhead * size[0] * size[1])
    if covered(regions, size) + overhead * max(0, len(regions) - 1) > limit:
        return "whole"
    return regions


def pasted(region, size, rim=RIM):
    """The part of a rendered region pasted over the previous frame: the region less ``rim``
    pixels on each side that is inside the frame (a side on the frame's edge has no neighbour)."""
    x0, y0, x1, y1 = region
    width, height = size
    return (
        x0 + rim if x0 > 0 else 0,
        y0 + rim if y0 > 0 else 0,
        x1 - rim if x1 < width else width,
        y1 - rim if y1 < height else height,
    )


def composite(previous, rendered, region, rim=RIM):
    """The previous frame's pixels (height x width x channels, rows from the bottom) with the
    ``rendered`` frame's pixels inside the pasted part of ``region`` (see ``pasted``)."""
    height, width = previous.shape[:2]
    if rendered.shape != previous.shape:
        raise ValueError(f"the rendered region's image is {rendered.shape}, the previous frame {previous.shape}")
    x0, y0, x1, y1 = pasted(region, (width, height), rim)
    result = previous.copy()
    result[y0:y1, x0:x1] = rendered[y0:y1, x0:x1]
    return result


def margin_pixels(size, filter_width):
    """The margin around changed objects, in pixels: the pixel filter's reach, the soft shadows'
    and bounced light's (``SHADING_MARGIN`` of the height) and the rim that is not pasted."""
    return math.ceil(filter_width) + math.ceil(SHADING_MARGIN * size[1]) + RIM


# -- the bpy part -------------------------------------------------------------------------


def uses_regions(scene):
    """Whether the scene's engine renders regions (see OVERHEAD)."""
    return scene.render.engine in OVERHEAD


def overhead(scene):
    return OVERHEAD[scene.render.engine]


def filter_width(scene):
    """The pixel filter's width, in pixels, of the scene's engine."""
    return scene.cycles.filter_width if scene.render.engine == "CYCLES" else scene.render.filter_size


def _digest(*parts):
    digest = hashlib.blake2b(digest_size=16)
    for part in parts:
        digest.update(part if isinstance(part, bytes) else np.asarray(part, dtype=np.float32).tobytes())
    return digest.digest()


def view_projection(scene, depsgraph, size):
    """The camera's projection times its world-to-camera matrix, for a frame of ``size``."""
    camera = scene.camera
    projection = camera.calc_matrix_camera(depsgraph, x=size[0], y=size[1])
    return np.array(projection @ camera.matrix_world.inverted())


LIGHT_SETTINGS = ("energy", "color", "shadow_soft_size", "size", "size_y", "spot_size", "spot_blend")


def _view_digest(scene, matrix):
    parts = [matrix]
    for obj in scene.objects:
        if obj.type == "LIGHT":
            light = obj.data
            settings = [getattr(light, name) for name in LIGHT_SETTINGS if hasattr(light, name)]
            parts += [obj.name.encode(), bytes([obj.hide_render]), np.array(obj.matrix_world), np.hstack(settings)]
    world = scene.world
    if world is not None:
        parts.append(np.array(world.color))
        for node in world.node_tree.nodes if world.node_tree else ():
            for socket in node.inputs:
                value = getattr(socket, "default_value", None)
                if isinstance(value, (float, int)) or (hasattr(value, "__len__") and not isinstance(value, str)):
                    parts.append(np.hstack([value]).astype(np.float32))
    return _digest(*parts)


GEOMETRY = ("MESH", "CURVE", "SURFACE", "FONT", "META")  # the kinds whose evaluated geometry becomes a mesh


def _points_of(obj_eval):
    """An evaluated object's points in its own space and its faces' material indices."""
    mesh = obj_eval.data if obj_eval.type == "MESH" else obj_eval.to_mesh()
    try:
        points = np.empty(3 * len(mesh.vertices), dtype=np.float32)
        mesh.vertices.foreach_get("co", points)
        materials = np.empty(len(mesh.polygons), dtype=np.int32)
        mesh.polygons.foreach_get("material_index", materials)
    finally:
        if obj_eval.type != "MESH":
            obj_eval.to_mesh_clear()
    return points.reshape(-1, 3), materials


def _instance_part(instance, frame):
    """(digest parts, points in the world) of one instance of the evaluated scene."""
    obj_eval = instance.object
    world = np.array(instance.matrix_world)
    slots = [slot.material for slot in obj_eval.material_slots]
    animated = any(m is not None and (m.animation_data or (m.node_tree and m.node_tree.animation_data)) for m in slots)
    names = "|".join(m.name if m is not None else "" for m in slots).encode()
    points, materials = _points_of(obj_eval)
    parts = [world, points, materials.astype(np.float32), names, np.array([frame if animated else 0])]
    return parts, points @ world[:3, :3].T + world[:3, 3]


def frame_state(scene, depsgraph, size):
    """The FrameState of the scene's current (evaluated) frame: every instance the evaluated scene
    holds, an object's own geometry under its name and each instance its geometry nodes make
    (such as a readout's glyphs) under its own key, so only the glyphs that change are rendered
    again. An object that renders but is not in the evaluated scene (hidden in the viewport only)
    cannot be read: it counts as changed everywhere."""
    matrix = view_projection(scene, depsgraph, size)
    state = FrameState(_view_digest(scene, matrix))
    owners = set()
    for instance in depsgraph.object_instances:
        owner = (instance.parent if instance.is_instance else instance.object).original
        if owner.hide_render or instance.object.type not in GEOMETRY:
            continue
        owners.add(owner.name)
        key = (owner.name, tuple(instance.persistent_id)) if instance.is_instance else owner.name
        parts, points = _instance_part(instance, scene.frame_current)
        state.objects[key] = (_digest(*parts), screen_box(matrix, points, size))
    everywhere = (0.0, 0.0, float(size[0]), float(size[1]))
    for obj in scene.objects:
        if obj.type in GEOMETRY and not obj.hide_render and obj.name not in owners and not obj.visible_get():
            state.objects[obj.name] = (_digest(np.array([scene.frame_current])), everywhere)
    return state


def read_pixels(path):
    """A PNG's pixels (height x width x 4 floats, rows from the bottom) through Blender's reader."""
    import bpy

    image = bpy.data.images.load(str(path))
    try:
        width, height = image.size
        pixels = np.empty(width * height * 4, dtype=np.float32)
        image.pixels.foreach_get(pixels)
        return pixels.reshape(height, width, 4)
    finally:
        bpy.data.images.remove(image)


def write_pixels(pixels, path):
    """Write pixels (as ``read_pixels`` gives them) to the PNG ``path`` (RGB, 8 bits), each byte as read."""
    import bpy

    height, width = pixels.shape[:2]
    image = bpy.data.images.new("QD Region Composite", width, height, alpha=False)
    try:
        image.pixels.foreach_set(pixels.ravel())
        image.filepath_raw = os.fspath(path)
        image.file_format = "PNG"
        image.save()
    finally:
        bpy.data.images.remove(image)


class Regions:
    """Render a scene's frames one after another, each over the one rendered before it:
    ``render(path)`` after each ``frame_set``. ``fraction`` is the part of the last frame rendered
    (None where the engine renders whole frames, as Workbench does: there it says nothing)."""

    def __init__(self, scene, size):
        self.scene, self.size = scene, size
        self.enabled = uses_regions(scene)
        self.margin, self.limit = margin_pixels(size, filter_width(scene)), AREA_LIMIT
        self.previous, self.pixels, self.fraction = None, None, 1.0 if self.enabled else None
        self.scratch = tempfile.TemporaryDirectory(prefix="qd-region-") if self.enabled else None

    def close(self):
        if self.scratch is not None:
            self.scratch.cleanup()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def render(self, path, render_whole):
        """Render the current frame into the PNG ``path``: whole by ``render_whole(scene, path)``,
        or its changed regions over the previous frame."""
        if not self.enabled:
            render_whole(self.scene, path)
            return
        import bpy

        state = frame_state(self.scene, bpy.context.evaluated_depsgraph_get(), self.size)
        decision = plan(self.previous, state, self.size, self.margin, overhead(self.scene), self.limit)
        if decision == "whole":
            self.fraction = 1.0
            render_whole(self.scene, path)
            self.pixels = read_pixels(path)
        else:
            self.fraction = covered(decision, self.size)
            scratch = Path(self.scratch.name) / "region.png"
            for region in decision:
                with bordered(self.scene, border(region, self.size)):
                    render_whole(self.scene, scratch)
                self.pixels = composite(self.pixels, read_pixels(scratch), region)
            write_pixels(self.pixels, path)
        self.previous = state


BORDER_SETTINGS = ("use_border", "use_crop_to_border", "border_min_x", "border_max_x", "border_min_y", "border_max_y")


@contextlib.contextmanager
def bordered(scene, fractions):
    """The scene's render border set to ``fractions`` (min_x, max_x, min_y, max_y), not cropped,
    for a block; the border settings as they were after it."""
    render = scene.render
    saved = [getattr(render, name) for name in BORDER_SETTINGS]
    try:
        for name, value in zip(BORDER_SETTINGS, (True, False, *fractions)):
            setattr(render, name, value)
        yield
    finally:
        for name, value in zip(BORDER_SETTINGS, saved):
            setattr(render, name, value)
