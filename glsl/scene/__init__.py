"""Stage 1 of glsl/: a Graph becomes GLSL. The code generator (codegen.py) and the scene
library it draws from (library.py and the .glsl files here: the functions map() calls)."""
