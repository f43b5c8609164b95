"""Entry points for the render engine and for scripts: read a Blender scene into a Graph.

    graph, node_map = scene_graph(scene)            # tree + render + camera sections
    graph, node_map = tree_to_graph(tree)           # just the nodes
    render_section(scene), camera_section(scene, camera_obj)
    refresh_diagnostics(tree) -> [Problem]          # also what the node editor shows
    subscribe(fn)                                   # fn(tree) after a tree or its groups changed

For a final render pass the evaluated scene (depsgraph.scene): its tree pointer leads to the
evaluated tree, whose animated and driven values are those of the frame being rendered.
node_map values are live Blender nodes: use them at once, never keep them past the call.
"""
from ..sdf_nodes import Graph, Problem
from .convert import NodeMap, graph_to_tree, tree_to_graph  # noqa: F401
from .diagnostics import refresh as refresh_diagnostics  # noqa: F401
from .events import subscribe, unsubscribe  # noqa: F401
from .scene_settings import camera_section, render_section  # noqa: F401

NO_TREE = "the scene has no SDF tree: choose one in Render Properties > SDF Raymarch"


def scene_graph(scene, camera_obj=None, view_layer=None):
    """(Graph, NodeMap) of the tree `scene` renders, with its `render` section and, when there
    is a camera, its `camera` section. A scene without a tree gives an empty graph whose
    validate() says so."""
    tree = scene.sdf_raymarch.tree
    if tree is None:
        graph, node_map = Graph(), NodeMap()
        graph._load_problems.append(Problem(None, NO_TREE))
    else:
        graph, node_map = tree_to_graph(tree)
    graph.sections["render"] = render_section(scene, view_layer)
    camera = camera_section(scene, camera_obj)
    if camera:
        graph.sections["camera"] = camera
    return graph, node_map
