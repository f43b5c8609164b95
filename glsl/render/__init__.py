"""The moderngl renderer: Blender's camera maths (camera.py), the sphere tracer and its
shading (raymarch.glsl and the settings it reads), the renderer (renderer.py) and image files
(image_io.py, OpenImageIO)."""
