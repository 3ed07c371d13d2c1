"""What qd writes outside Blender's own data: the web twin (a self-contained page), its File >
Export operator, and ``safe_write``, the one place where every output file is written under a
temporary name, verified and renamed. May import everything below the interface.
"""
