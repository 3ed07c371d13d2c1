"""Small Blender helpers with one job each. May import bpy, ``qd_addon.core`` and
``qd_addon.presentation``; never the kinds, the interface or the exports above it.

- ``animation``: keyframes across Blender's action APIs (4.2 to 5.x)
- ``exact_states``: the states qd keyed, kept in double precision beside their single-precision keys
- ``assets``: the shipped files in assets/ (the fonts)
- ``belt_frame``: the belt's frame arrows (figure 8), drawn by the demonstrator whose frame they show
- ``lookup``: finding a demonstrator's belt and tag, a rig, the objects of a role
- ``materials``: materials shared by every kind, made once per file
- ``meshes``: primitives, topology from index arrays, per-frame vertex writes
- ``objects``: linking parts under their parent, labels, shells, selection
- ``roles``: the identifiers of an object's role, each named once
- ``placement``: new rigs clear of everything else; views and cameras from the paper's eyepoint
- ``stamp``: the readout burnt into renders (the render stamp's note)
- ``rotation_path``: an object's or pose bone's rotation sampled frame by frame
- ``path_signature``: what a rotation path depends on (keys, constraints, parents), digested
- ``quaternion_curves``: quaternion F-curves: keys read, flips found, keys negated
- ``validation``: settings checked against their property's range however they were written
"""
