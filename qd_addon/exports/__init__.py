"""What qd writes outside Blender's own data, every file through ``safe_write``. May import
everything below the pipeline.

- ``web_twin``: the lesson page (a web twin, one self-contained file) of a keyed scene
- ``live_page``: the live page: the demonstrator computed in the browser
- ``web_export``: File > Export > Web Twin
"""
