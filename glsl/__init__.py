"""Everything GLSL: the library of .glsl files, the code generator, the moderngl renderer and
the exporters. Standard library plus moderngl and OpenImageIO; no bpy, no numpy."""
