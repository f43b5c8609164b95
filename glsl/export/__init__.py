"""Exports: GLSL snippets, Shadertoy, WebGL 2 and a self-contained HTML viewer (exporters.py),
with the entry points, the export camera and the HTML template beside it."""
