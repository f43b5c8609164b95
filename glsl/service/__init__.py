"""The render process: every GPU job of the add-on (the live viewport, F12 and `blender -b`,
the mesh bake, the exports) runs in a process of its own with its own interpreter and EGL
context, so no GPU work ever holds Blender's interpreter lock (moderngl keeps it while the
driver works). client.py starts it and talks to it from Blender's side without blocking;
server.py is the process; protocol.py is what they share: JSON lines over a pipe, pixels in
shared memory. Standard library plus the render, mesh and export stages; no bpy."""
