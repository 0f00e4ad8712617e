"""The package's errors."""

from __future__ import annotations


class RosToolsError(Exception):
    """Root of curtainbot_ros_tools' errors."""


class DuplicateNodeError(RosToolsError):
    """Another node with this node's fully qualified name is on the graph."""

    def __init__(self, name: str, count: int) -> None:
        super().__init__(
            f"node {name} is already on the graph ({count} nodes of that name, this one included): "
            "refusing to start a second one (two of them would both act on the same goals and commands)"
        )
        self.name, self.count = name, count
