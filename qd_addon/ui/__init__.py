"""The user interface: operators, the N-panel, the viewport overlay and Interactive Mode. May
import everything below it (the pipeline, the exports, ``timeline``, ``handlers``,
``properties``, the kinds, the helpers, the core); nothing imports it but the add-on's
``register``.
"""
