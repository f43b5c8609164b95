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


def parse_size(text):
    try:
        w, h = text.lower().split("x")
        w, h = int(w), int(h)
    except ValueError:
        raise CliError(f"--size must look like 640x360, not {text!r}") from None
    if not (0 < w <= 65536 and 0 < h <= 65536):
        raise CliError(f"--size {text}: width and height must be between 1 and 65536")
    return w, h
