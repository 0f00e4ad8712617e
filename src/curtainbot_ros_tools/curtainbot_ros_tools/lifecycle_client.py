"""The client side of a managed (lifecycle) node: its `change_state` and `get_state` services,
as `ros2 lifecycle set/get` use them, for the operator and the tests where that CLI is absent."""

from __future__ import annotations

from lifecycle_msgs.srv import ChangeState, GetState
from rclpy.node import Node
from rclpy.task import Future

# The transitions' labels, which the service resolves in the node's current state
# ("shutdown" leaves unconfigured, inactive and active alike).
TRANSITIONS = ("configure", "activate", "deactivate", "cleanup", "shutdown")


class LifecycleClient:
    def __init__(self, node: Node, managed_node: str) -> None:
        """managed_node: the managed node's fully qualified name, as `/hydraulics_driver`."""
        self.managed_node = managed_node
        self._change = node.create_client(ChangeState, f"{managed_node}/change_state")
        self._get = node.create_client(GetState, f"{managed_node}/get_state")

    def is_ready(self) -> bool:
        return self._change.service_is_ready() and self._get.service_is_ready()

    def change_state(self, transition: str) -> Future:
        """Request a transition by name (TRANSITIONS); the future's result has `success`."""
        if transition not in TRANSITIONS:
            raise ValueError(f"unknown lifecycle transition {transition!r}; expected one of {', '.join(TRANSITIONS)}")
        request = ChangeState.Request()
        request.transition.label = transition
        return self._change.call_async(request)

    def get_state(self) -> Future:
        """The future's result has `current_state.label` (unconfigured, inactive, active, finalized)."""
        return self._get.call_async(GetState.Request())
