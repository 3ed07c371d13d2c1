"""Text for numpy-only pictures: glyphs read from a TrueType font and filled into a coverage mask.

The plots of ``scripts/plot_paths.py`` label their spheres without Blender or an imaging
library. The fonts are the DejaVu fonts in ``assets/fonts`` (the movies' fonts). A glyph's
outline is its contours of quadratic B-splines (on-curve and off-curve points, with implied
on-curve points between two off-curve ones), flattened into polygons and filled by the
non-zero winding rule on a supersampled grid. Composite glyphs are assembled from their parts
(offsets and scales; no point matching, which the DejaVu glyphs used here do not need).
No bpy here.
"""

import struct
from functools import lru_cache

import numpy as np

from ..blender import assets

FONT = "fonts/DejaVuSans.ttf"
CURVE_STEPS = 6  # line segments a quadratic curve is flattened into
MAX_CHARACTERS = 200
MAX_COMPONENTS = 16  # parts of a composite glyph


class Font:
    """A TrueType font's outlines and advance widths, in ems."""

    def __init__(self, data):
        self.data = data
        count = struct.unpack(">H", data[4:6])[0]
        self.tables = {}
        for n in range(count):
            tag, _, offset, length = struct.unpack(">4sIII", data[12 + 16 * n : 28 + 16 * n])
            self.tables[tag.decode("latin-1")] = offset
        head = self.tables["head"]
        self.units = struct.unpack(">H", data[head + 18 : head + 20])[0]
        self.long_offsets = struct.unpack(">h", data[head + 50 : head + 52])[0] == 1
        self.metrics = struct.unpack(">H", data[self.tables["hhea"] + 34 : self.tables["hhea"] + 36])[0]
        self.cmap = self._unicode_map()

    def _unicode_map(self):
        data, cmap = self.data, self.tables["cmap"]
        for n in range(struct.unpack(">H", data[cmap + 2 : cmap + 4])[0]):
            platform, encoding, offset = struct.unpack(">HHI", data[cmap + 4 + 8 * n : cmap + 12 + 8 * n])
            sub = cmap + offset
            if platform == 3 and encoding == 1 and struct.unpack(">H", data[sub : sub + 2])[0] == 4:
                return sub
        raise ValueError("the font has no Unicode (format 4) character map")

    def glyph_index(self, character):
        """The glyph of ``character``; ValueError if the font lacks it."""
        data, sub, code = self.data, self.cmap, ord(character)
        segments = struct.unpack(">H", data[sub + 6 : sub + 8])[0] // 2
        ends = struct.unpack(f">{segments}H", data[sub + 14 : sub + 14 + 2 * segments])
        base = sub + 16 + 2 * segments
        starts = struct.unpack(f">{segments}H", data[base : base + 2 * segments])
        deltas = struct.unpack(f">{segments}h", data[base + 2 * segments : base + 4 * segments])
        range_base = base + 4 * segments
        ranges = struct.unpack(f">{segments}H", data[range_base : range_base + 2 * segments])
        for s in range(segments):
            if starts[s] <= code <= ends[s]:
                if ranges[s] == 0:
                    glyph = (code + deltas[s]) & 0xFFFF
                else:
                    at = range_base + 2 * s + ranges[s] + 2 * (code - starts[s])
                    glyph = struct.unpack(">H", data[at : at + 2])[0]
                    glyph = (glyph + deltas[s]) & 0xFFFF if glyph else 0
                if glyph:
                    return glyph
        raise ValueError(f"the font has no glyph for {character!r}")

    def advance(self, glyph):
        row = self.tables["hmtx"] + 4 * min(glyph, self.metrics - 1)
        return struct.unpack(">H", self.data[row : row + 2])[0] / self.units

    def _glyph_data(self, glyph):
        loca = self.tables["loca"]
        if self.long_offsets:
            start, end = struct.unpack(">II", self.data[loca + 4 * glyph : loca + 4 * glyph + 8])
        else:
            start, end = (2 * v for v in struct.unpack(">HH", self.data[loca + 2 * glyph : loca + 2 * glyph + 4]))
        return self.tables["glyf"] + start, end - start

    def contours(self, glyph, depth=0):
        """The glyph's outline: a list of closed polygons (n, 2) in ems, y up."""
        offset, length = self._glyph_data(glyph)
        if length == 0:
            return []
        contour_count = struct.unpack(">h", self.data[offset : offset + 2])[0]
        if contour_count >= 0:
            return self._simple(offset, contour_count)
        if depth > 2:
            raise ValueError("composite glyphs nested too deeply")
        return self._composite(offset, depth)

    def _simple(self, offset, contour_count):
        data = self.data
        at = offset + 10
        ends = struct.unpack(f">{contour_count}H", data[at : at + 2 * contour_count])
        at += 2 * contour_count
        at += 2 + struct.unpack(">H", data[at : at + 2])[0]  # skip the instructions
        count = ends[-1] + 1 if ends else 0
        flags = []
        while len(flags) < count:
            flag = data[at]
            at += 1
            repeat = 0
            if flag & 8:
                repeat = data[at]
                at += 1
            flags.extend([flag] * (repeat + 1))
        coordinates = []
        for short, same in ((2, 16), (4, 32)):
            value, values = 0, []
            for flag in flags[:count]:
                if flag & short:
                    delta = data[at]
                    at += 1
                    value += delta if flag & same else -delta
                elif not flag & same:
                    value += struct.unpack(">h", data[at : at + 2])[0]
                    at += 2
                values.append(value)
            coordinates.append(values)
        points = np.array(coordinates, dtype=float).T / self.units
        on_curve = np.array([bool(flag & 1) for flag in flags[:count]])
        polygons, start = [], 0
        for end in ends:
            polygons.append(_flatten(points[start : end + 1], on_curve[start : end + 1]))
            start = end + 1
        return polygons

    def _composite(self, offset, depth):
        data, at, polygons = self.data, offset + 10, []
        for _ in range(MAX_COMPONENTS):
            flags, glyph = struct.unpack(">HH", data[at : at + 4])
            at += 4
            if flags & 1:
                dx, dy = struct.unpack(">hh", data[at : at + 4])
                at += 4
            else:
                dx, dy = struct.unpack(">bb", data[at : at + 2])
                at += 2
            matrix = np.eye(2)
            if flags & 8:
                matrix *= struct.unpack(">h", data[at : at + 2])[0] / 16384
                at += 2
            elif flags & 0x40:
                matrix = np.diag(struct.unpack(">hh", data[at : at + 4])) / 16384
                at += 4
            elif flags & 0x80:
                matrix = np.array(struct.unpack(">hhhh", data[at : at + 8]), dtype=float).reshape(2, 2) / 16384
                at += 8
            if not flags & 2:
                raise ValueError("composite glyphs placed by point matching are not supported")
            shift = np.array([dx, dy]) / self.units
            polygons += [polygon @ matrix + shift for polygon in self.contours(glyph, depth + 1)]
            if not flags & 0x20:
                return polygons
        raise ValueError(f"a composite glyph of more than {MAX_COMPONENTS} parts")


def _flatten(points, on_curve):
    """A closed contour of quadratic B-spline points as a polygon."""
    if not on_curve.any():  # all off-curve: start at the midpoint of the first two
        points = np.vstack([(points[0] + points[-1]) / 2, points])
        on_curve = np.concatenate([[True], on_curve])
    start = int(np.argmax(on_curve))
    points, on_curve = np.roll(points, -start, axis=0), np.roll(on_curve, -start)
    outline, n = [points[0]], len(points)
    steps = np.linspace(0.0, 1.0, CURVE_STEPS + 1)[1:, None]
    k = 1
    while k <= n:
        point, on = points[k % n], on_curve[k % n]
        if on:
            outline.append(point)
            k += 1
            continue
        following = points[(k + 1) % n]
        end = following if on_curve[(k + 1) % n] else (point + following) / 2
        begin = outline[-1]
        outline.extend((1 - steps) ** 2 * begin + 2 * (1 - steps) * steps * point + steps**2 * end)
        k += 2 if on_curve[(k + 1) % n] else 1
    return np.array(outline)


@lru_cache(maxsize=2)
def font(name=FONT):
    with open(assets.path(name), "rb") as handle:
        return Font(handle.read())


def layout(text, name=FONT):
    """The polygons of ``text`` set on a baseline at y = 0 from x = 0 (ems), and its width (ems)."""
    if len(text) > MAX_CHARACTERS:
        raise ValueError(f"text longer than {MAX_CHARACTERS} characters: {text[:20]!r}...")
    typeface, pen, polygons = font(name), 0.0, []
    for character in text:
        glyph = typeface.glyph_index(character)
        polygons += [polygon + [pen, 0.0] for polygon in typeface.contours(glyph)]
        pen += typeface.advance(glyph)
    return polygons, pen


def coverage(polygons, width, height, supersample=4):
    """The fraction of each pixel (height, width) inside ``polygons`` (pixel coordinates, y down),
    by the non-zero winding rule at supersample x supersample points a pixel."""
    rows, columns = height * supersample, width * supersample
    winding = np.zeros((rows, columns + 1))
    y = (np.arange(rows) + 0.5) / supersample
    for polygon in polygons:
        a, b = polygon, np.roll(polygon, -1, axis=0)
        (x0, y0), (x1, y1) = a.T, b.T
        low, high = np.minimum(y0, y1), np.maximum(y0, y1)
        crossing = (y[:, None] >= low) & (y[:, None] < high)
        row, edge = np.nonzero(crossing)
        fraction = (y[row] - y0[edge]) / (y1[edge] - y0[edge])
        x = x0[edge] + fraction * (x1[edge] - x0[edge])
        column = np.clip(np.ceil(x * supersample - 0.5), 0, columns).astype(int)
        np.add.at(winding, (row, column), np.where(y1[edge] > y0[edge], 1.0, -1.0))
    inside = np.cumsum(winding, axis=1)[:, :columns] != 0
    return inside.reshape(height, supersample, width, supersample).mean(axis=(1, 3))


def text_mask(text, size, name=FONT):
    """``text`` at ``size`` pixels an em: its coverage (h, w) and the baseline's row in it."""
    polygons, advance = layout(text, name)
    ascent, descent = 0.95, 0.25  # DejaVu Sans's tallest glyphs and deepest descenders, in ems
    width, height = int(np.ceil(advance * size)) + 2, int(np.ceil((ascent + descent) * size)) + 2
    baseline = 1 + ascent * size
    pixels = [np.stack([1 + polygon[:, 0] * size, baseline - polygon[:, 1] * size], axis=1) for polygon in polygons]
    return coverage(pixels, width, height), baseline
