"""Movies checked against their own frames, bpy-free (for the bpy module's tests and the real
binary's): ffmpeg (imageio-ffmpeg's) decodes a movie's frame and a PNG, compares their colours,
and reads the chapter marks back."""

import re
import subprocess

import imageio_ffmpeg
import numpy as np

SIZE = 640, 360
# The lesson "i j" at a pace of its own, the same whatever the defaults: at 10 frames a second
# 1 is held over frames 1-20 (its caption read for 2 s), x i's caption is read over 21-35, i turns
# over 36-40 and is held over 41-60, when j begins; HELD is a frame of that hold.
PACE = ["--program", "i j", "--multiply-seconds", "0.5", "--hold-seconds", "1", "--fps", "10"]
FRAMES, HELD = 52, 46
CHAPTERS = ["q = 1", "q = i"]
FFMPEG = imageio_ffmpeg.get_ffmpeg_exe()


def decoded(path, frame=0):
    """Frame ``frame`` of a movie or an image as uint8 RGB (height, width, 3), decoded by ffmpeg."""
    raw = subprocess.run(
        [FFMPEG, "-v", "error", "-i", str(path), "-vf", f"select=eq(n\\,{frame})", "-frames:v", "1"]
        + ["-f", "rawvideo", "-pix_fmt", "rgb24", "-"],
        capture_output=True,
        check=True,
    ).stdout
    return np.frombuffer(raw, np.uint8).reshape(SIZE[1], SIZE[0], 3)


def chapter_titles(movie):
    """The titles of the movie's chapter marks, as ffmpeg reads them back."""
    metadata = subprocess.run(
        [FFMPEG, "-v", "error", "-i", str(movie), "-f", "ffmetadata", "-"], capture_output=True, text=True, check=True
    ).stdout
    sections = metadata.split("[CHAPTER]")[1:]
    titles = [line[6:] for section in sections for line in section.splitlines() if line.startswith("title=")]
    return [re.sub(r"\\(.)", r"\1", title) for title in titles]


def flat(image, spread, radius=2):
    """Where the image varies by at most ``spread``/255 in every channel over a 5x5 window: away
    from the edges that H.264's half-resolution colour (2x2 pixels a sample) blurs."""
    padded = np.pad(image.astype(int), ((radius, radius), (radius, radius), (0, 0)), mode="edge")
    windows = np.lib.stride_tricks.sliding_window_view(padded, (2 * radius + 1, 2 * radius + 1), axis=(0, 1))
    return (windows.max(axis=(-1, -2)) - windows.min(axis=(-1, -2)) <= spread).all(axis=-1)


def assert_same_colours(movie, png, frame):
    """The movie's frame has the PNG's colours within 3/255: the backdrop away from edges, the
    belt's orange face and the tag's purple side (their shaded inner parts; the tag's flatter
    still, so the blue k of the readout's thin strokes is not taken for it), each by its median
    difference (H.264's own losses scatter single pixels; a colour transform moves them all)."""
    expected, found = decoded(png).astype(int), decoded(movie, frame).astype(int)
    inner = flat(expected, 16)
    regions = {
        "backdrop": (expected == expected[2, 2]).all(axis=-1) & flat(expected, 0),
        "belt": (expected[..., 0] - expected[..., 2] > 60) & inner,
        "tag": (expected[..., 2] - expected[..., 1] > 30) & (expected[..., 0] < 100) & flat(expected, 8),
    }
    assert [region.sum() > 50 for region in regions.values()] == [True] * 3
    for name, region in regions.items():
        bias = np.abs(found[region].mean(axis=0) - expected[region].mean(axis=0))
        spread = np.median(np.abs(found[region] - expected[region]), axis=0)
        assert max(bias.max(), spread.max()) <= 3, (name, found[region].mean(axis=0), expected[region].mean(axis=0))
