"""SDF node catalogue and scene graph: pure standard library, no bpy, no numpy."""
from . import nodes, program, evaluate, settings, points  # noqa: F401  (nodes declares the node types)
from .catalog import CATALOG, CATEGORIES, NodeType, Param
from .errors import HeightfieldError, Problem, SceneError
from .graph import FORMAT, VERSION, Graph, Node

__all__ = ["CATALOG", "CATEGORIES", "NodeType", "Param", "Graph", "Node", "Problem", "SceneError",
           "HeightfieldError", "FORMAT", "VERSION"]
