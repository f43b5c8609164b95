"""Entry points for the render engine, the operators and scripts: read a Blender scene into a Graph.

    graph, node_map = render_graph(scene, depsgraph)   # SDF objects + render section, as a frame renders it
    graph, node_map = scene_graph(scene)               # the same + the camera section (files, exports)
    graph, node_map = tree_to_graph(tree)              # just the nodes
    render_section(scene), camera_section(scene, camera_obj)
    refresh_diagnostics(tree) -> [Problem]             # also what the node editor shows
    subscribe(fn)                                      # fn(tree) after a tree or its groups changed

The scene's SDF is the union of its visible SDF objects (addon/sdf_objects.py), each tree placed
by its object's world matrix, joined by the object's blend (sdf_nodes/compose.py); a scene-level
tree (`scene.sdf_raymarch.tree`, add-on 0.1.0) is one more part at the origin. Read through a
depsgraph, the trees are its evaluated copies, whose animated and driven values are those of the
frame being rendered, and the objects are what it shows (hidden ones left out, instances and
parents placed).
node_map values are live Blender nodes: use them at once, never keep them past the call.
A scene without a tree gives an empty graph whose validate() (and check()) says so.
"""
from ..sdf_nodes import compose
from . import sdf_objects
from .node_tree.convert import NodeMap, graph_to_tree, tree_to_graph  # noqa: F401
from .node_tree.diagnostics import refresh as refresh_diagnostics  # noqa: F401
from .node_tree.events import subscribe, unsubscribe  # noqa: F401
from .scene_settings import camera_section, render_section  # noqa: F401
from .sdf_objects import preview_root  # noqa: F401

NO_TREE = compose.NOTHING


def render_graph(scene, depsgraph=None, preview=False, view_layer=None, only=None):
    """(Graph, NodeMap) of what `scene` renders, with its `render` section: the union of its
    visible SDF objects (see the module doc). depsgraph: read the objects and trees as
    evaluated there (a frame of an animation, `blender -b -a`, a render farm: the originals are
    not updated by an animation render); without one, the scene's own evaluated depsgraph.
    preview: show the node chosen with "Preview This Node" instead of the output. only: the
    SDF object (an Object, or its name) to read alone, placed as in the scene."""
    parts, node_map = sdf_objects.scene_parts(scene, depsgraph, view_layer, preview, only)
    graph = compose.compose(parts)
    # Scene Time reads the frame being rendered (sdf_nodes/fields.py)
    graph.frame = scene.frame_current + scene.frame_subframe
    graph.fps = scene.render.fps / (scene.render.fps_base or 1.0)
    if getattr(scene, "sdf_raymarch", None) is not None:  # an operator registered alone has no settings
        graph.sections["render"] = render_section(scene, view_layer)
    return graph, node_map


def scene_graph(scene, camera_obj=None, view_layer=None, only=None):
    """(Graph, NodeMap) of what `scene` renders (or of the SDF object `only`), with its `render`
    section and, when there is a camera, its `camera` section: what a scene file or an export
    carries."""
    graph, node_map = render_graph(scene, view_layer=view_layer, only=only)
    camera = camera_section(scene, camera_obj)
    if camera:
        graph.sections["camera"] = camera
    return graph, node_map


SOURCE_ITEMS = [("SCENE", "Scene", "The union of the scene's visible SDF objects, in world space"),
                ("ACTIVE", "Active Object", "The active SDF object alone, placed as it is in the scene")]


def source_graph(context, source="SCENE"):
    """(Graph, NodeMap) an operator acts on: the scene's union, or with source "ACTIVE" the
    active SDF object alone (an empty graph saying why when there is none)."""
    only = None
    if source == "ACTIVE":
        obj = sdf_objects.active_sdf_object(context)
        if obj is None:
            graph, node_map = compose.compose([]), NodeMap()
            graph._load_problems[:] = [compose.Problem(None, NO_ACTIVE)]
            graph.sections["render"] = render_section(context.scene, context.view_layer)
            return graph, node_map
        only = obj
    return scene_graph(context.scene, only=only)


NO_ACTIVE = "no active SDF object: select one (an empty carrying an SDF tree), or act on the whole scene"
