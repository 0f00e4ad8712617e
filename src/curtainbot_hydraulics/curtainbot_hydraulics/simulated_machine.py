"""The simulated machine on the mock bus: the simulated motion controller hosted by a node.

The simulated machine and the driver run in one process, two nodes on one executor
(`hydraulics_sim`, see machine_host). The node moves frames between the virtual buses and
`SimulatedMotionController` on a timer at the controller's feedback rate.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np
from rclpy.node import Node

from curtainbot_hydraulics.bus_layout import build_layout
from curtainbot_hydraulics.can_bus import ReceivedFrame
from curtainbot_hydraulics.can_database import default_database_path
from curtainbot_hydraulics.codec import Codec
from curtainbot_hydraulics.driver_config import DriverConfig
from curtainbot_hydraulics.exceptions import HydraulicsError
from curtainbot_hydraulics.machine_host import MachineBuses, spin_with_driver
from curtainbot_hydraulics.simulated_controller import ControllerTiming, SimulatedMotionController
from curtainbot_model.config import RobotConfig, default_config_path, load_robot_config
from curtainbot_model.cylinder_set import CylinderSet

MAX_STEP_PERIODS = 10  # a stalled executor does not make the machine jump further than this


def nominal_extension(robot: RobotConfig) -> np.ndarray:
    """Cylinder extensions [m] at the middle of every joint's range."""
    q = np.array([0.5 * (j.lower + j.upper) for j in robot.joints])
    cylinders = CylinderSet(robot)
    return cylinders.lengths(q) - cylinders.retracted_length


class SimulatedMachineNode(Node):
    """Hosts a SimulatedMotionController on the (virtual) CAN channels."""

    def __init__(
        self,
        node_name: str = "simulated_machine",
        *,
        context=None,
        config: DriverConfig | None = None,
        timing: ControllerTiming | None = None,
        load_force: float | np.ndarray = 0.0,
        tap: Callable[[bool, ReceivedFrame | tuple[int, int, bytes]], None] | None = None,
    ) -> None:
        """tap(received, frame): sees every frame the machine receives (True, a ReceivedFrame with
        python-can's timestamp) and sends (False, (channel, frame ID, data)), e.g. for a benchmark."""
        # No parameter services: nothing to set at run time, and every service is one more entity
        # for the executor (shared with the driver) to walk on every wait.
        super().__init__(node_name, context=context, start_parameter_services=False)
        self.tap = tap
        self.config = config or DriverConfig()
        robot = load_robot_config(self.config.robot_config or default_config_path())
        codec = Codec.from_file(self.config.dbc_file or default_database_path())
        layout = build_layout(self.config.layout, robot.cylinder_names, self.config.bitrate, self.config.fd)
        self.timing = timing or ControllerTiming(feedback_rate=self.config.feedback_rate)
        self.controller = SimulatedMotionController(
            robot, codec, layout, nominal_extension(robot), timing=self.timing, load_force=load_force
        )
        self.buses = MachineBuses(self.config)
        self.period = 1.0 / self.timing.feedback_rate
        self.last_step = time.monotonic()
        self.backlog = 0.0  # [s] wall-clock time not simulated yet (less than one physics step)
        self.create_timer(self.period, self.step_callback)

    def step_callback(self) -> None:
        # The simulated machine keeps wall-clock time (the driver's timeouts are wall-clock):
        # it advances by the time since the last step, at most MAX_STEP_PERIODS periods, in
        # whole physics steps (the remainder is carried to the next call). A timer that fires a
        # little late then still costs two physics steps per 5 ms period, not three.
        now = time.monotonic()
        self.backlog += min(max(now - self.last_step, 0.0), MAX_STEP_PERIODS * self.period)
        self.last_step = now
        h = self.timing.physics_step
        dt = math.floor(self.backlog / h + 1e-6) * h if h > 0.0 else self.backlog
        if dt <= 0.0:
            return
        self.backlog = max(self.backlog - dt, 0.0)
        received, sent = self.buses.step(self.controller, dt, self)
        if self.tap is not None:
            for frame in received:
                self.tap(True, frame)
            for frame in sent:
                self.tap(False, frame)

    def destroy_node(self) -> None:
        self.buses.close()
        super().destroy_node()


def main(args=None) -> None:
    """Console script `hydraulics_sim`: the driver and the simulated machine in one executor."""
    from curtainbot_hydraulics.driver_node import HydraulicsDriverNode

    def add_nodes(nodes: list) -> None:
        nodes.append(SimulatedMachineNode())
        nodes.append(HydraulicsDriverNode())
        if nodes[-1].get_parameter("autoconfigure").value:
            nodes[-1].configure_or_raise()

    spin_with_driver("hydraulics_sim", add_nodes, (HydraulicsError,), args)


if __name__ == "__main__":
    main()
