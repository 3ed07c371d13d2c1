"""The look of the renders: the tag stands out from what is behind it and the text from its
background (the WCAG contrast ratios); Cycles' engine defaults and its choice of device.

How the pixels are picked (``qd_addon/pipeline/contrast.py``): each frame is rendered twice,
once as it is and once with the measured objects hidden (the tags, or the captions and
readouts); the measured pixels are those that change by more than a tenth in some channel, each
one's contrast taken between its two values: the object against exactly what is behind it.
The tag must reach 3:1 on at least half of its pixels (the plate: the light labels on it are
meant to stand out from the plate, not from the backdrop); the text 4.5:1 on at least a tenth of
its pixels, the strokes' cores (the rest are their anti-aliased edges).
Workbench and Cycles are measured on every frame here; EEVEE (software OpenGL here: some 1 s a
sample whatever the size, on top of some 3 s a render) on one, at one sample, and on all of them,
at the quality's samples, by ``benchmarks/bench_look.py``.
"""

import bpy
import numpy as np
import pytest

from qd_addon.blender import lookup
from qd_addon.pipeline import engines, glyphs, presets, readout_glyphs, scene
from qd_addon.pipeline.contrast import contrast_ratio, covered_contrasts, object_contrasts, relative_luminance
from qd_addon.presentation import typeset
from tests.pipeline.conftest import read_png

SIZE = (640, 360)  # the text's strokes about two pixels wide, an edge-on tag more than its edges
EEVEE_SIZE = (160, 90)
SAMPLES = {"workbench": 2, "cycles": 4, "eevee": 1}  # Workbench's 2: FXAA, as its final renders
FRAMES = {"fig1": "best", "hold-k": 130, "hold-k trick": "middle"}  # frame 130: the tag in front of the belt


def test_the_contrast_ratio_is_wcags():
    white, black = relative_luminance([1.0, 1.0, 1.0]), relative_luminance([0.0, 0.0, 0.0])
    assert (white, black) == (pytest.approx(1.0), 0.0)
    assert contrast_ratio(white, black) == pytest.approx(21.0)
    assert relative_luminance([1.0, 0.0, 0.0]) == pytest.approx(0.2126)
    # WCAG's own boundary for normal text on white: #767676 is 4.54:1, #777777 is 4.48:1.
    assert contrast_ratio(relative_luminance(np.array([0x76] * 3) / 255), white) == pytest.approx(4.54, abs=0.005)
    assert contrast_ratio(relative_luminance(np.array([0x77] * 3) / 255), white) == pytest.approx(4.48, abs=0.005)


def test_covered_contrasts_measure_only_what_the_object_covers():
    behind = np.full((4, 4, 3), 0.9)
    drawn = behind.copy()
    drawn[1:3, 1:3] = 0.0  # the object: four black pixels
    drawn[0, 0] = 0.85  # a change too small to be the object's
    # sRGB 0.9 is relative luminance 0.7874: (0.7874 + 0.05) / 0.05 against black
    np.testing.assert_allclose(covered_contrasts(drawn, behind), [16.75] * 4, atol=0.01)


def staged_frame(program, engine, size):
    preset_name = program.split()[0]
    built, preset, animated = scene.build_scene(
        scene.SceneOptions(program=preset_name, engine=engine, resolution=size, samples=SAMPLES[engine])
    )
    frame = FRAMES[program]
    built.frame_set(presets.key_frames(built, animated, preset)[frame] if isinstance(frame, str) else frame)
    return built, animated


def texts(built):
    return [obj for obj in built.objects if "qd_caption" in obj] + [obj for obj, _ in readout_glyphs.readouts(built)]


@pytest.mark.parametrize(
    "engine, program",
    [(engine, program) for engine in ("workbench", "cycles") for program in FRAMES] + [("eevee", "hold-k")],
)
def test_the_tag_stands_out_from_what_is_behind_it(tmp_path, engine, program):
    built, animated = staged_frame(program, engine, EEVEE_SIZE if engine == "eevee" else SIZE)
    ratios = object_contrasts(built, [lookup.tag_of(belt) for belt in animated.belts], tmp_path)
    assert ratios.size > 40 * len(animated.belts)  # the tags are in view, some 40 pixels or more each
    assert np.median(ratios) >= 3.0, f"the tag's median contrast is {np.median(ratios):.2f}:1"


@pytest.mark.parametrize("engine", ["workbench", "cycles"])
@pytest.mark.parametrize("program", ["fig1", "hold-k"])
def test_the_text_stands_out_from_its_background(tmp_path, engine, program):
    built, _ = staged_frame(program, engine, SIZE)
    ratios = object_contrasts(built, texts(built), tmp_path)
    assert ratios.size > 500  # a caption and the readout
    assert np.percentile(ratios, 90) >= 4.5, f"the text's cores reach {np.percentile(ratios, 90):.2f}:1"


@pytest.mark.parametrize(
    "devices, backend",
    [
        ([], None),
        ([("CPU", "Xeon")], None),
        ([("CPU", "Xeon"), ("CUDA", "RTX 4090"), ("OPTIX", "RTX 4090")], "OPTIX"),
        ([("CUDA", "GTX 1080"), ("CPU", "Ryzen")], "CUDA"),
        ([("HIP", "RX 7900"), ("CPU", "Ryzen")], "HIP"),
        ([("METAL", "Apple M2"), ("CPU", "Apple M2")], "METAL"),
        ([("ONEAPI", "Arc A770"), ("CPU", "Core")], "ONEAPI"),
    ],
)
def test_cycles_renders_on_a_gpu_when_there_is_one(devices, backend):
    assert engines.gpu_backend(devices) == backend


def test_cycles_falls_back_to_the_cpu_without_a_gpu():
    bpy.ops.wm.read_homefile(use_empty=True)
    built = bpy.context.scene
    built.cycles.device = "GPU"
    backend = engines.use_gpu_if_present(built)
    found = {device.type for device in bpy.context.preferences.addons["cycles"].preferences.devices}
    if found <= {"CPU"}:  # this machine (no GPU): the CPU
        assert backend is None and built.cycles.device == "CPU"
    else:
        assert backend in found and built.cycles.device == "GPU"


def test_final_cycles_denoises_on_a_gpu_where_blender_has_openimagedenoise(capsys, monkeypatch):
    monkeypatch.setattr(engines, "use_gpu_if_present", lambda scene, verbose=False: "OPTIX")
    built, _, _ = scene.build_scene(scene.SceneOptions(program="fig1", engine="cycles", resolution=EEVEE_SIZE))
    assert built.cycles.samples == scene.QUALITIES["final"][1]["cycles"]
    import _cycles  # Cycles' own module, there once bpy has loaded Cycles

    assert built.cycles.use_denoising == _cycles.with_openimagedenoise
    assert ("denoising is unavailable" in capsys.readouterr().out) != _cycles.with_openimagedenoise


def test_final_cycles_on_the_cpu_renders_adaptive_samples_undenoised_with_a_fixed_seed(capsys, monkeypatch):
    monkeypatch.setattr(engines, "use_gpu_if_present", lambda scene, verbose=False: None)
    built, _, _ = scene.build_scene(scene.SceneOptions(program="fig1", engine="cycles", resolution=EEVEE_SIZE))
    assert built.cycles.use_adaptive_sampling and not built.cycles.use_denoising
    assert not built.cycles.use_animated_seed
    assert "denoising" not in capsys.readouterr().out


def test_without_openimagedenoise_cycles_on_a_gpu_says_so_once_and_renders(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(engines, "has_denoiser", lambda: False)  # as in Debian's Blender
    monkeypatch.setattr(
        engines, "use_gpu_if_present", lambda scene, verbose=False: "OPTIX"
    )  # the scene's device stays the CPU
    built, _, _ = scene.build_scene(scene.SceneOptions(program="fig1", engine="cycles", resolution=(64, 36), samples=8))
    assert not built.cycles.use_denoising and built.cycles.device == "CPU"
    said = [line for line in capsys.readouterr().out.splitlines() if "denoising is unavailable" in line]
    assert len(said) == 1
    built.render.filepath = str(tmp_path / "noisy.png")
    bpy.ops.render.render(write_still=True)
    assert read_png(tmp_path / "noisy.png").shape == (36, 64, 4)


TEXT_SIZE = (1280, 720)
TALL = 18  # px: the least ink height of a readout's digit or an axis label at 1280x720
INK = 0.5  # a pixel's least change (in some channel) that counts it as a stroke's core


def rendered(built, path):
    built.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    return read_png(path)[::-1, :, :3]  # rows from the top


def pixel(built, point):
    """(column, row from the top) of a world point in the rendered frame."""
    from bpy_extras.object_utils import world_to_camera_view

    x, y, _ = world_to_camera_view(built, built.camera, point)
    return x * TEXT_SIZE[0], (1 - y) * TEXT_SIZE[1]


def glyph_cells(built, display):
    """(character, left, top, right, baseline) in pixels of each glyph a readout instances: its
    advance wide, from one em above its baseline."""
    from mathutils import Vector

    cells = []
    for instance in bpy.context.evaluated_depsgraph_get().object_instances:
        if instance.is_instance and instance.parent and instance.parent.original == display:
            character, _ = glyphs.character_of(instance.object.original.name)
            to_world = instance.matrix_world.copy()
            left, baseline = pixel(built, to_world @ Vector((0, 0, 0)))
            right, top = pixel(built, to_world @ Vector((typeset.advance(character), 1.0, 0)))
            cells.append((character, int(left), int(top), int(right), int(baseline)))
    return cells


def rows_spanned(mask):
    rows = np.flatnonzero(mask.any(axis=1))
    return rows[-1] - rows[0] + 1 if rows.size else 0


def box(mask):
    rows, columns = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    return rows[0], rows[-1], columns[0], columns[-1]


def readout_ink(built, display, ink):
    """A readout's ink (the changed pixels in its glyphs' cells, descenders included) and each
    digit's ink height, in the inner columns of its cell down to its baseline."""
    mine = np.zeros_like(ink)
    heights = []
    for character, left, top, right, baseline in glyph_cells(built, display):
        mine[top : baseline + (baseline - top) // 3, left:right] = True
        if character.isdigit():
            heights.append(rows_spanned(ink[top : baseline + 2, left + 1 : right]))
    return ink & mine, heights


def without_labels(root):
    """The stand's mesh without the axis labels (their vertex groups' vertices)."""
    import bmesh

    mesh = root.data.copy()
    groups = {group.index for group in root.vertex_groups if group.name.startswith("QD Axis Label")}
    editing = bmesh.new()
    editing.from_mesh(mesh)
    layer = editing.verts.layers.deform.verify()
    bmesh.ops.delete(editing, geom=[v for v in editing.verts if set(v[layer].keys()) & groups], context="VERTS")
    editing.to_mesh(mesh)
    editing.free()
    return mesh


def label_boxes(built, root):
    """Each axis label's box in pixels (left, top, right, bottom): its vertices', padded 2 px."""
    boxes = {}
    for group in root.vertex_groups:
        if group.name.startswith("QD Axis Label"):
            members = [v.co for v in root.data.vertices if group.index in {g.group for g in v.groups}]
            points = np.array([pixel(built, root.matrix_world @ co) for co in members])
            boxes[group.name[-1]] = (*(points.min(axis=0) - 2).astype(int), *(points.max(axis=0) + 3).astype(int))
    return boxes


@pytest.mark.parametrize("program", ["fig2", "i", "belt-trick"])
def test_readouts_and_axis_labels_are_18_px_tall_and_apart(tmp_path, program):
    """Measured in a 1280x720 render: the frame again without the readouts and the axis labels
    (removed from the stand's mesh) gives their ink; a digit's ink height in its glyph's columns,
    a label's in the box of its vertices; the readouts' inks in boxes that do not meet."""
    built, _, animated = scene.build_scene(
        scene.SceneOptions(program=program, engine="workbench", resolution=TEXT_SIZE, samples=2)
    )
    built.frame_set(built.frame_end)
    full = rendered(built, tmp_path / "full.png")
    displays = [display for display, _ in readout_glyphs.readouts(built)]
    (root,) = [obj for obj in built.objects if any(g.name.startswith("QD Axis Label") for g in obj.vertex_groups)]
    labels = label_boxes(built, root)
    for display in displays:
        display.hide_render = True
    root.data = without_labels(root)
    ink = np.abs(full - rendered(built, tmp_path / "without.png")).max(axis=-1) > INK
    boxes = []
    for display in displays:
        mine, heights = readout_ink(built, display, ink)
        assert len(heights) >= 16 and min(heights) >= TALL, heights
        boxes.append(box(mine))
    assert len(boxes) == len(animated.belts)  # the Dirac belts have none
    for n, (top, bottom, left, right) in enumerate(boxes):  # no two readouts' inks share a row and a column
        for other_top, other_bottom, other_left, other_right in boxes[n + 1 :]:
            assert bottom < other_top or other_bottom < top or right < other_left or other_right < left
    heights = {name: rows_spanned(ink[top:bottom, left:right]) for name, (left, top, right, bottom) in labels.items()}
    assert sorted(heights) == ["i", "j", "k"] and min(heights.values()) >= TALL, heights
