"""Meshes from the field: the bake (bake.py, GPU sampling passes beside it), marching cubes
(marching_cubes.py) and mesh files (files.py: OBJ and PLY)."""
