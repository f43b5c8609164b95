"""The errors and problems every part of the project reports to users."""
import json
from dataclasses import dataclass
from typing import Optional


class SceneError(Exception):
    """A problem with a scene that the user must fix; str() is one readable line."""


class HeightfieldError(SceneError):
    """A heightfield's image or grid cannot be had; str() is one line naming node and file."""


@dataclass(frozen=True)
class Problem:
    """One thing wrong with a graph: the node that causes it (None: the graph as a whole) and a
    readable message."""
    node: Optional[str]
    message: str

    def __str__(self):
        return f"node {node_name(self.node)}: {self.message}" if self.node is not None else self.message


def node_name(node_id):
    """A node id as messages quote it: 'id', or as a JSON string when it holds characters that
    would break the one line a message is (a newline, a tab, a control character)."""
    text = str(node_id)
    return f"'{text}'" if text.isprintable() else json.dumps(text)
