"""The errors and problems every part of the project reports to users."""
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
        return f"node '{self.node}': {self.message}" if self.node is not None else self.message
