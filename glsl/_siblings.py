"""sdf_nodes, found beside this package.

Inside Blender the checkout is the extension `bl_ext.<repo>.<id>` and glsl is its subpackage
`bl_ext.<repo>.<id>.glsl`; in the checkout (tests, `python -m glsl`) glsl is a top-level
package. Either way sdf_nodes is its sibling, so it is imported relative to glsl's parent —
no sys.path edits.
"""
import importlib

_parent = __name__.rsplit(".", 2)[0] if __name__.count(".") >= 2 else ""
sdf_nodes = importlib.import_module(f"{_parent}.sdf_nodes" if _parent else "sdf_nodes")
