"""Values where they enter the add-on: a setting is checked against its property's range
however it was written (the interface and Python clamp to the range but let NaN through;
ID properties, ``obj.qd["s_max"] = ...``, and saved files skip the range altogether).

``check`` raises ValueError naming the object, the property and the value, so that an
operator can report it and change nothing, and the frame handler can report it once and
leave the object as it was.
"""

import math


def check(settings, names):
    """The values of the numeric settings ``names`` of a property group (``obj.qd``,
    ``obj.qd_dirac``), each finite and within its property's hard range; ValueError otherwise."""
    properties = settings.bl_rna.properties
    values = []
    for name in names:
        value = getattr(settings, name)
        prop = properties[name]
        if not (math.isfinite(value) and prop.hard_min <= value <= prop.hard_max):
            raise ValueError(
                f"{settings.id_data.name}: {prop.name} ({name}) is {value!r}, outside "
                f"{prop.hard_min:g} to {prop.hard_max:g}"
            )
        values.append(value)
    return values


def finite_vector(settings, name, longest=math.inf):
    """A vector setting (``w``, ``q``) as floats, finite and no longer than ``longest``;
    ValueError naming it otherwise. (The interface stores an infinite value as the largest
    float, so a length bound is what refuses it.)"""
    values = [float(c) for c in getattr(settings, name)]
    if not all(math.isfinite(c) for c in values) or math.hypot(*values) > longest:
        prop = settings.bl_rna.properties[name]
        bound = "" if longest == math.inf else f" no longer than {longest:g}"
        raise ValueError(f"{settings.id_data.name}: {prop.name} ({name}) is {values}: it needs finite values{bound}")
    return values
