"""Mesh grids on the GPU: a triangle mesh sampled into a signed distance grid (sampler.py,
sample.glsl), and its 3D texture in the renderer (glsl/heightfield/textures.py Textures.mesh_grid)."""
