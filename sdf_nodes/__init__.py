"""SDF node catalogue and scene graph: pure standard library, no bpy, no numpy."""
from . import nodes, program, evaluate, settings, points  # noqa: F401  (nodes declares the node types)
from .catalog import CATALOG, CATEGORIES, NodeType, Param
from .graph import FORMAT, VERSION, Graph, Node, Problem, SceneError

__all__ = ["CATALOG", "CATEGORIES", "NodeType", "Param", "Graph", "Node", "Problem", "SceneError",
           "FORMAT", "VERSION"]
