"""Everything GLSL, in stages that import one way: scene (Graph to GLSL) <- heightfield
(textures) <- render (the renderer) <- export, mesh. Standard library plus moderngl and
OpenImageIO; no bpy, no numpy. docs/architecture.md draws the picture."""
