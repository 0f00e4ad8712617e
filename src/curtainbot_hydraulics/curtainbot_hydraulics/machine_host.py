"""Hosting a simulated machine next to the driver: its end of the mock CAN bus and the process.

python-can's `virtual` bus connects buses of one process only, so a simulated machine (the
rod-plant one here, MuJoCo's in curtainbot_sim) and the real driver node share a process
and one executor. `MachineBuses` is the machine's end of the driver's channels, polled once
per machine step (no receive threads next to the driver's); `spin_with_driver` is that
process's main.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from rclpy.node import Node

from curtainbot_hydraulics.can_bus import CanBusSet, ReceivedFrame
from curtainbot_hydraulics.driver_config import DriverConfig
from curtainbot_hydraulics.exceptions import BusError
from curtainbot_ros_tools.node_process import ros_process, spin_until_stopped

Frame = tuple[int, int, bytes]  # (channel index, CAN ID, data)


class CanMachine(Protocol):
    """A simulated machine behind the bus: frames in, time advanced, frames out."""

    def receive_frames(self, frames: list[Frame]) -> None: ...

    def advance(self, dt: float) -> list[Frame]: ...


class MachineBuses:
    """The machine's end of the driver's CAN channels."""

    def __init__(self, config: DriverConfig) -> None:
        self.buses = CanBusSet(
            config.interface, config.channels, config.bitrate, config.fd, config.data_bitrate, 0.05, 1.0, threaded=False
        )
        failures = self.buses.open(0.0)
        if failures:
            raise BusError(f"simulated machine cannot open its buses: {failures}")

    def step(self, machine: CanMachine, dt: float, node: Node) -> tuple[list[ReceivedFrame], list[Frame]]:
        """The frames received since the last step into `machine`, `dt` [s] of its time, its
        frames onto the bus (a failed send is logged, at most once a second)."""
        received = self.buses.drain()
        machine.receive_frames([f[:3] for f in received if not f.is_error_frame])
        sent = machine.advance(dt)
        for channel, frame_id, data in sent:
            try:
                self.buses.send(channel, frame_id, data)
            except BusError as error:
                node.get_logger().error(str(error), throttle_duration_sec=1.0)
        return received, sent

    def close(self) -> None:
        self.buses.close()


def spin_with_driver(
    name: str, add_nodes: Callable[[list[Node]], None], errors: tuple[type[Exception], ...], args=None
) -> None:
    """Console-script main: the nodes `add_nodes` appends (as it creates them, so that a
    failure half-way still destroys the ones made) on one executor until SIGINT / shutdown;
    the driver brings the axes to HOLD on the way out. A configuration error from `errors`
    ends the process with status 1 and its message."""
    from curtainbot_hydraulics.driver_node import HydraulicsDriverNode

    with ros_process(args) as stop:
        nodes: list[Node] = []
        try:
            add_nodes(nodes)
            spin_until_stopped(nodes, stop)
        except errors as error:
            print(f"{name}: {error}")
            raise SystemExit(1) from error
        finally:
            for node in nodes:
                if isinstance(node, HydraulicsDriverNode):
                    node.hold_and_close()
            for node in reversed(nodes):
                node.destroy_node()
