"""Heightfield textures on the GPU: height images read through OpenImageIO, and the cone and
reach maps computed by the GPU passes beside this file. The renderer binds them; so do the
exporters that embed them."""
