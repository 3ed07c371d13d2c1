"""The tag reads: at every state a movie dwells on, the label naming it faces the camera in the tag
inset, unhidden and at least 24 px tall at 1280x720; rendered at 640x360, it stands upright (its
bar below it), and the four labels and their upside-down forms differ from one another.

The state's label comes from the tag's own rotation in its demonstrator (section 2.2: 1, i, j, k,
signs aside), the label's vertices from the tag mesh's vertex groups, the view from Blender's
evaluated objects (the inset's constraint applied), its camera matrix and its ray casts."""

import bpy
import numpy as np
import pytest
from mathutils import Vector

from qd_addon.pipeline import output
from qd_addon.pipeline import scene as scene_module
from tests.pipeline.conftest import read_png
from tests.pipeline.test_framing import camera_transform

LABELLED = ["default", "fig1", "fig2", "fig3", "hold-k", "ijk", "plate", "i -i j -j k"]
MIN_HEIGHT = 24 / 720  # of the frame's height
MIN_FACING = 0.5  # the cosine between the label's normal and the way to the camera: within 60 degrees


def state_label(tag):
    """'1', 'i', 'j' or 'k': the unit the tag's rotation in its demonstrator stands for (q and -q
    alike), None between them."""
    q = np.abs(np.array(tag.matrix_basis.to_quaternion()))
    return "1ijk"[int(q.argmax())] if q.max() > 0.999 else None


def inset_of(scene, belt):
    """The belt's tag as the inset shows it, or the tag itself where there is no inset (fig1)."""
    return next(
        (obj for obj in scene.objects if obj.get("qd_inset") == belt.name and obj.data == belt.qd.tag.data), belt.qd.tag
    )


def evaluated_matrix(obj):
    return obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).matrix_world


def label_points(obj, tag, label):
    """World positions of ``label``'s vertices on ``obj`` (the tag or its inset: one mesh)."""
    group = tag.vertex_groups[label].index
    matrix = evaluated_matrix(obj)
    return np.array([tuple(matrix @ v.co) for v in obj.data.vertices if any(g.group == group for g in v.groups)])


def reading(scene, belt):
    """(the state's label, its height in the frame's heights, the cosine between its front's
    normal and the way to the camera, how many of its outermost points in the picture (left,
    right, bottom, top) a ray from the camera does not reach first: hidden)."""
    tag = belt.qd.tag
    label = state_label(tag)
    inset = inset_of(scene, belt)
    points = label_points(inset, tag, label)
    clip = np.c_[points, np.ones(len(points))] @ camera_transform(scene).T
    picture = clip[:, :2] / clip[:, 3:]
    centre = points.mean(axis=0)
    normal = np.linalg.svd(points - centre)[2][2]  # a label is flat
    outwards = centre - np.array(evaluated_matrix(inset) @ sum((Vector(c) for c in inset.bound_box), Vector()) / 8)
    normal *= np.sign(normal @ outwards)  # its front, away from the plate
    camera = np.array(scene.camera.matrix_world.translation)
    towards = camera - centre
    depsgraph = bpy.context.evaluated_depsgraph_get()
    hidden = 0
    for index in {picture[:, 0].argmin(), picture[:, 0].argmax(), picture[:, 1].argmin(), picture[:, 1].argmax()}:
        target = Vector(points[index])
        hit, location, _, _, obj, _ = scene.ray_cast(depsgraph, Vector(camera), (target - Vector(camera)).normalized())
        hidden += not (hit and obj.original == inset and (location - target).length < 0.01 * np.linalg.norm(towards))
    return label, 0.5 * np.ptp(picture[:, 1]), float(normal @ towards / np.linalg.norm(towards)), hidden


def dwelt_frames(scene, animated):
    """The middle frame of every hold of the lead demonstrator's lesson, and the last frame."""
    holds = [(1 + s.still + 1 + s.end - 1) // 2 for s in animated.schedule.segments if s.end > s.still]
    return sorted({*holds, scene.frame_end})


@pytest.mark.parametrize("program", LABELLED)
def test_the_state_label_faces_the_camera_unhidden_and_tall_in_the_inset(program):
    built, _, animated = scene_module.build_scene(scene_module.SceneOptions(program=program))
    readings = []
    for frame in dwelt_frames(built, animated):
        built.frame_set(frame)
        belts = animated.belts if frame == built.frame_end and program != "fig1" else animated.belts[:1]
        readings += [(frame, belt.name, *reading(built, belt)) for belt in belts]
    faults = [r for r in readings if r[2] is None or r[3] < MIN_HEIGHT or r[4] < MIN_FACING or r[5]]
    assert len(readings) >= 2 and not faults, faults
    assert {r[2] for r in readings} >= ({"1", "i", "j", "k"} if program == "i -i j -j k" else {"1"})


FORMS = {"1": ("i", "start"), "i": ("i", "end"), "j": ("j", "end"), "k": ("k", "end")}  # program, frame
PARTNERS = {"1": "j", "j": "1", "i": "k", "k": "i"}  # the label on the same side (figure 1)


@pytest.fixture(scope="module")
def rendered_forms(tmp_path_factory):
    """{label: (upright mask, upside-down mask of the label beside it)} cut from the tag inset of
    640x360 Workbench renders at the states 1, i, j and k."""
    forms = {}
    for label, (program, when) in FORMS.items():
        built, _, animated = scene_module.build_scene(scene_module.SceneOptions(program=program, resolution=(640, 360)))
        frame = 1 if when == "start" else built.frame_end
        belt = animated.belts[0]
        built.frame_set(frame)
        assert state_label(belt.qd.tag) == label
        inset = inset_of(built, belt)
        boxes = {}
        for name in ("1", "i", "j", "k"):
            points = label_points(inset, belt.qd.tag, name)
            clip = np.c_[points, np.ones(len(points))] @ camera_transform(built).T
            boxes[name] = 0.5 * (clip[:, :2] / clip[:, 3:] + 1)
        path = tmp_path_factory.mktemp("forms") / f"{label}.png"
        output.render_still(built, frame, path)
        pixels = read_png(path)[:, :, :3].mean(axis=2)  # Blender reads rows from the bottom, as the frame's y
        forms[label] = tuple(mask_of(pixels, boxes[name]) for name in (label, PARTNERS[label]))
    return forms


def mask_of(pixels, picture_points, pad=1):
    """The label's ink, light on the tag's dark plate, within the box of its projected vertices
    (and ``pad`` pixels about it)."""
    height, width = pixels.shape
    x0, y0 = np.floor(picture_points.min(axis=0) * (width, height)).astype(int) - pad
    x1, y1 = np.ceil(picture_points.max(axis=0) * (width, height)).astype(int) + pad
    return pixels[y0:y1, x0:x1] > 0.6


def runs(mask):
    """The row bands (first, last) that hold ink, from the bottom, split by empty rows."""
    rows = np.flatnonzero(mask.any(axis=1))
    breaks = np.flatnonzero(np.diff(rows) > 1)
    return list(zip(rows[np.r_[0, breaks + 1]], rows[np.r_[breaks, len(rows) - 1]]))


def bar_below(mask):
    """True if the label's bar is at its bottom: of its two end bands the one with more ink to a
    row (a bar is as wide as the glyph's advance and solid; a glyph's strokes, or an i's dot, are not)."""
    bands = runs(mask)
    return ink_per_row(mask, bands[0]) > ink_per_row(mask, bands[-1])


def ink_per_row(mask, band):
    return mask[band[0] : band[1] + 1].sum() / (band[1] - band[0] + 1)


def glyph_height(mask):
    """The label's height in pixels without its bar."""
    bands = runs(mask)
    glyph = bands[1:] if bar_below(mask) else bands[:-1]
    return glyph[-1][1] - glyph[0][0] + 1


def trimmed(mask):
    rows, columns = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    return mask[rows[0] : rows[-1] + 1, columns[0] : columns[-1] + 1]


def difference(a, b):
    """Where one of two masks has ink and the other none, each trimmed to its ink and centred on
    one canvas."""
    a, b = trimmed(a), trimmed(b)
    height, width = max(a.shape[0], b.shape[0]), max(a.shape[1], b.shape[1])
    canvases = []
    for mask in (a, b):
        canvas = np.zeros((height, width), dtype=bool)
        top, left = (height - mask.shape[0]) // 2, (width - mask.shape[1]) // 2
        canvas[top : top + mask.shape[0], left : left + mask.shape[1]] = mask
        canvases.append(canvas)
    return canvases[0] ^ canvases[1]


def largest_patch(mask):
    """The pixels of the largest 4-connected patch of ``mask``."""
    seen, largest = np.zeros_like(mask), 0
    for start in zip(*np.nonzero(mask)):
        if seen[start]:
            continue
        seen[start], stack, size = True, [start], 0
        while stack:  # each pixel enters once: bounded by the mask's size
            y, x = stack.pop()
            size += 1
            for near in ((y + 1, x), (y - 1, x), (y, x + 1), (y, x - 1)):
                if 0 <= near[0] < mask.shape[0] and 0 <= near[1] < mask.shape[1] and mask[near] and not seen[near]:
                    seen[near] = True
                    stack.append(near)
        largest = max(largest, size)
    return largest


def test_each_state_label_renders_upright_and_tall_its_partner_upside_down(rendered_forms):
    for label, (upright, upside_down) in rendered_forms.items():
        assert bar_below(upright) and not bar_below(upside_down), label
        assert glyph_height(upright) >= 12, (label, glyph_height(upright))  # 24 px at 1280x720, halved


def test_the_eight_forms_differ_from_one_another_at_640x360(rendered_forms):
    """Any two forms differ by a patch of at least 3x3 pixels (a stroke here is 3 px wide): the
    hook of an upside-down j against an upside-down i, the descender of j against i."""
    masks = {
        form: mask
        for label, pair in rendered_forms.items()
        for form, mask in zip((label, f"{PARTNERS[label]} upside down"), pair)
    }
    assert len(masks) == 8
    names = sorted(masks)
    closest = min((largest_patch(difference(masks[a], masks[b])), a, b) for a in names for b in names if a < b)
    assert closest[0] >= 9, closest


def test_fig1_reads_in_the_main_view_at_640x360(tmp_path):
    """Figure 1 has no inset: its top view's 1 and its bottom view's k read upright, 12 px tall
    (24 at 1280x720), on the tags themselves."""
    built, _, animated = scene_module.build_scene(scene_module.SceneOptions(program="fig1", resolution=(640, 360)))
    output.render_still(built, 1, tmp_path / "fig1.png")
    pixels = read_png(tmp_path / "fig1.png")[:, :, :3].mean(axis=2)
    transform = camera_transform(built)
    for belt, label in zip(animated.belts, ("1", "k")):
        points = label_points(belt.qd.tag, belt.qd.tag, label)
        clip = np.c_[points, np.ones(len(points))] @ transform.T
        mask = mask_of(pixels, 0.5 * (clip[:, :2] / clip[:, 3:] + 1))
        assert bar_below(mask) and glyph_height(mask) >= 12, (label, glyph_height(mask))


def backdrop_pixels(scene, pixels, belt):
    """The rendered colours (0..1) of the pixels inside the inset's edge whose whole area shows
    its backdrop, the world: rays from the camera every half pixel over the pixel and 1.5 pixels
    beyond it (the reach of the engines' pixel filters) all meet nothing (Blender's ray casts on
    the evaluated scene); the tag, the edge and their anti-aliased rims left out."""
    height, width = pixels.shape[:2]
    camera = scene.camera
    corners = [camera.matrix_world @ corner for corner in camera.data.view_frame(scene=scene)]
    top_right, bottom_right, bottom_left, top_left = (np.array(corner) for corner in corners)
    eye = np.array(camera.matrix_world.translation)
    backdrop = next(
        o for o in scene.objects if o.get("qd_inset") == belt.name and o.name.startswith("QD Inset Backdrop")
    )
    box = frame_box_of(scene, backdrop)
    depsgraph = bpy.context.evaluated_depsgraph_get()

    def misses(u, v):
        point = bottom_left + u * (bottom_right - bottom_left) + v * (top_left - bottom_left)
        return not scene.ray_cast(depsgraph, Vector(eye), Vector(point - eye).normalized())[0]

    x0, y0 = int(box[0] * width) - 2, int(box[1] * height) - 2
    x1, y1 = int(np.ceil(box[2] * width)) + 2, int(np.ceil(box[3] * height)) + 2
    # rays every half pixel; a pixel's window reaches 1.5 pixels beyond its corners
    clear = np.array([[misses(x / width, y / height) for x in np.arange(x0, x1, 0.5)] for y in np.arange(y0, y1, 0.5)])
    kept = []
    for y in range(int(box[1] * height), int(np.ceil(box[3] * height))):
        for x in range(int(box[0] * width), int(np.ceil(box[2] * width))):
            rows, columns = slice(2 * (y - y0) - 3, 2 * (y - y0) + 6), slice(2 * (x - x0) - 3, 2 * (x - x0) + 6)
            if clear[rows, columns].all():
                kept.append(pixels[y, x, :3])
    return np.array(kept)


def frame_box_of(scene, obj):
    matrix = np.array(evaluated_matrix(obj))
    points = np.array([tuple(v.co) for v in obj.data.vertices]) @ matrix[:3, :3].T + matrix[:3, 3]
    clip = np.c_[points, np.ones(len(points))] @ camera_transform(scene).T
    xy = 0.5 * (clip[:, :2] / clip[:, 3:] + 1)
    return (*xy.min(axis=0), *xy.max(axis=0))


def times_k_frames(animated):
    """Frames through the tour's first x k: its start, a quarter, halfway, three quarters, its end
    (the turn itself, after the still while its caption is read)."""
    lesson = animated.schedule
    segment = next(s for s in lesson.segments if getattr(s.move, "axis", None) == "k")
    start = next(n for n in range(segment.start, segment.still) if np.any(lesson.w[n] != lesson.w[n - 1])) - 1
    return [1 + round(start + f * (segment.still - start)) for f in (0.0, 0.25, 0.5, 0.75, 1.0)]


@pytest.mark.parametrize(
    "engine, size, samples", [("workbench", (320, 180), 4), ("cycles", (320, 180), 4), ("eevee", (160, 90), 1)]
)
def test_the_inset_backdrop_is_flat_while_the_tag_turns(tmp_path, engine, size, samples):
    """The inset's backdrop: one colour, its standard deviation at most 1/255 in each channel,
    at frames through the tour's x k (where a grey wedge, the tag's shadow, grew in it), and on
    the last frame of the tour; EEVEE (slow here: some 1 s a sample whatever the size) on one
    frame, at one sample."""
    built, _, animated = scene_module.build_scene(
        scene_module.SceneOptions(program="default", engine=engine, resolution=size, samples=samples)
    )
    frames = times_k_frames(animated)[2:3] if engine == "eevee" else [*times_k_frames(animated), built.frame_end]
    spreads = []
    for frame in frames:
        path = tmp_path / f"{frame}.png"
        output.render_still(built, frame, path)
        colours = backdrop_pixels(built, read_png(path), animated.belts[0])
        assert len(colours) > 0.05 * (0.22 * size[1]) ** 2, (frame, len(colours))  # beside the tag
        spreads.append((frame, float(colours.std(axis=0).max() * 255)))
    assert all(spread <= 1.0 for _, spread in spreads), spreads
