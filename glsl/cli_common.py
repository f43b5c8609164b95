"""Shared pieces of the command lines: loading a scene with one-line errors."""
import sys

from ._siblings import sdf_nodes


class CliError(Exception):
    """Printed as one line, exit status 1."""


def load_scene(path):
    graph = sdf_nodes.Graph.load(path)
    graph.check()
    return graph


def fail(message):
    print(f"error: {message}", file=sys.stderr)
    return 1
