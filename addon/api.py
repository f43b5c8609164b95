"""Entry points for the render engine, the operators and scripts: read a Blender scene into a Graph.

    graph, node_map = render_graph(scene, depsgraph)   # tree + render section, as a frame renders it
    graph, node_map = scene_graph(scene)               # the same + the camera section (files, exports)
    graph, node_map = tree_to_graph(tree)              # just the nodes
    render_section(scene), camera_section(scene, camera_obj)
    refresh_diagnostics(tree) -> [Problem]             # also what the node editor shows
    subscribe(fn)                                      # fn(tree) after a tree or its groups changed

For a final render pass the evaluated scene (depsgraph.scene): its tree pointer leads to the
evaluated tree, whose animated and driven values are those of the frame being rendered.
node_map values are live Blender nodes: use them at once, never keep them past the call.
A scene without a tree gives an empty graph whose validate() (and check()) says so.
"""
from ..sdf_nodes import Graph, Problem
from .node_tree.convert import NodeMap, graph_to_tree, tree_to_graph  # noqa: F401
from .node_tree.diagnostics import refresh as refresh_diagnostics  # noqa: F401
from .node_tree.events import subscribe, unsubscribe  # noqa: F401
from .scene_settings import camera_section, render_section  # noqa: F401

NO_TREE = "no SDF tree chosen: pick one in Render Properties > SDF Raymarch"


def render_graph(scene, depsgraph=None, preview=False, view_layer=None):
    """(Graph, NodeMap) of the tree `scene` renders, with its `render` section.
    depsgraph: read the tree as evaluated there, so a frame of an animation (`blender -b -a`, a
    render farm) has that frame's keyframed and driven values: the scene's pointer leads to the
    original tree, which an animation render does not update. preview: show the node chosen
    with "Preview This Node" instead of the output."""
    # getattr: an operator also runs with only itself registered (its tests do that)
    tree = getattr(getattr(scene, "sdf_raymarch", None), "tree", None)
    if tree is None:  # an empty graph that says why
        graph, node_map = Graph(), NodeMap()
        graph.add_problem(Problem(None, NO_TREE))
        return graph, node_map
    if depsgraph is not None:
        try:
            tree = tree.original.evaluated_get(depsgraph)
        except (RuntimeError, ReferenceError):  # not in this depsgraph: the original will do
            pass
    graph, node_map = tree_to_graph(tree)
    # Scene Time reads the frame being rendered (sdf_nodes/fields.py)
    graph.frame = scene.frame_current + scene.frame_subframe
    graph.fps = scene.render.fps / (scene.render.fps_base or 1.0)
    if preview:
        root = preview_root(tree, node_map)
        if root is not None:
            graph = graph.subgraph(root)
    graph.sections["render"] = render_section(scene, view_layer)
    return graph, node_map


def scene_graph(scene, camera_obj=None, view_layer=None):
    """(Graph, NodeMap) of the tree `scene` renders, with its `render` section and, when there
    is a camera, its `camera` section: what a scene file or an export carries."""
    graph, node_map = render_graph(scene, view_layer=view_layer)
    camera = camera_section(scene, camera_obj)
    if camera:
        graph.sections["camera"] = camera
    return graph, node_map


def preview_root(tree, node_map):
    """The Graph id of the node chosen with "Preview This Node", if it is still there."""
    name = getattr(tree, "sdf_preview_node", "")
    if not name:
        return None
    for graph_id, node in node_map.items():
        if getattr(node, "name", None) == name:
            return graph_id
    return None
