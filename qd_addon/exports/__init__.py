"""What qd writes outside Blender's own data: the web twin (a self-contained page), the live
page, and the File > Export operator, every file through ``safe_write``. May import everything
below the pipeline.
"""
