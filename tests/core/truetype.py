"""A minimal TrueType reader for the tests: advance widths from the 'cmap' (format 4) and
'hmtx' tables, in ems."""

import struct


def _tables(data):
    count = struct.unpack(">H", data[4:6])[0]
    tables = {}
    for n in range(count):
        tag, _, offset, length = struct.unpack(">4sIII", data[12 + 16 * n:28 + 16 * n])
        tables[tag.decode()] = (offset, length)
    return tables


def _glyph_index(data, cmap, code):
    count = struct.unpack(">H", data[cmap + 2:cmap + 4])[0]
    for n in range(count):
        platform, encoding, offset = struct.unpack(">HHI", data[cmap + 4 + 8 * n:cmap + 12 + 8 * n])
        sub = cmap + offset
        if platform == 3 and encoding == 1 and struct.unpack(">H", data[sub:sub + 2])[0] == 4:
            segments = struct.unpack(">H", data[sub + 6:sub + 8])[0] // 2
            ends = struct.unpack(f">{segments}H", data[sub + 14:sub + 14 + 2 * segments])
            base = sub + 16 + 2 * segments
            starts = struct.unpack(f">{segments}H", data[base:base + 2 * segments])
            deltas = struct.unpack(f">{segments}h", data[base + 2 * segments:base + 4 * segments])
            range_base = base + 4 * segments
            ranges = struct.unpack(f">{segments}H", data[range_base:range_base + 2 * segments])
            for s in range(segments):
                if starts[s] <= code <= ends[s]:
                    if ranges[s] == 0:
                        return (code + deltas[s]) & 0xFFFF
                    at = range_base + 2 * s + ranges[s] + 2 * (code - starts[s])
                    glyph = struct.unpack(">H", data[at:at + 2])[0]
                    return (glyph + deltas[s]) & 0xFFFF if glyph else 0
            return 0
    raise ValueError("no Unicode BMP cmap")


def advances(path, characters):
    """{character: advance width in ems} for the font file at ``path``; 0 glyph means missing."""
    with open(path, "rb") as handle:
        data = handle.read()
    tables = _tables(data)
    units = struct.unpack(">H", data[tables["head"][0] + 18:tables["head"][0] + 20])[0]
    metrics = struct.unpack(">H", data[tables["hhea"][0] + 34:tables["hhea"][0] + 36])[0]
    hmtx = tables["hmtx"][0]
    result = {}
    for character in characters:
        glyph = _glyph_index(data, tables["cmap"][0], ord(character))
        if glyph == 0:
            result[character] = None
            continue
        row = min(glyph, metrics - 1)
        result[character] = struct.unpack(">H", data[hmtx + 4 * row:hmtx + 4 * row + 2])[0] / units
    return result
