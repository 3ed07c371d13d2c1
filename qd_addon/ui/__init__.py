"""The user interface. May import everything below it (the pipeline, the exports, ``timeline``,
``handlers``, ``properties``, the kinds, the helpers, the core); nothing imports it but
``qd_addon.register()``.

- ``operators``: thin operators with poll, over ``timeline`` and the kinds
- ``panel``: the sidebar's Quaternion tab
- ``labels``: labels measured in the interface's font and wrapped to the sidebar
- ``overlay``: the viewport readout
- ``interactive``: Interactive Mode's operator and its real-time pacing
- ``follow_panel``: Attach Belt, Find Quaternion Flips, Make Quaternions Continuous, their panel
- ``render_lesson``: Render Lesson: its dialog, progress and stop; its panel and Render menu entry
"""
