"""One cycle of the wbc node from its latest input messages, without ROS: missing or stale
inputs hold, the messages become the core's state and targets, the posture reference is
the posture of the first usable cycle, then the controller steps. The node runs it on its
timer; curtainbot_bags' regression re-runs it over a bag's recorded inputs."""

from __future__ import annotations

from collections.abc import Mapping

from curtainbot_wbc import conversions
from curtainbot_wbc.controller import WbcCommand, WholeBodyController
from curtainbot_wbc.exceptions import InvalidInputError

INPUTS = ("trunk_target", "end_effector_target", "swing_foot_targets", "joint_states", "base_state")


class ControlCycle:
    def __init__(self, controller: WholeBodyController) -> None:
        self.controller = controller
        self.leg_names = tuple(leg.name for leg in controller.robot.legs)
        self.joint_index = conversions.JointStateIndex(controller.robot.joint_names)
        self.posture_initialized = False

    def input_problem(self, latest: Mapping[str, object], now: float) -> str:
        """Why the inputs cannot be used this cycle ('' when they can); `now` [s] on the
        clock of the inputs' stamps."""
        stale_timeout = self.controller.config.stale_timeout
        for topic in INPUTS:
            msg = latest.get(topic)
            if msg is None:
                return f"no {topic} received yet"
            age = now - conversions.stamp_seconds(msg.header.stamp)
            if abs(age) > stale_timeout:
                return f"{topic} is stale ({age:.3f} s old, limit {stale_timeout} s)"
        return ""

    def run(self, latest: Mapping[str, object], now: float) -> WbcCommand:
        """The command of the cycle at time `now` [s] from the latest message of each input."""
        problem = self.input_problem(latest, now)
        state = None
        if not problem:
            try:
                state = conversions.robot_state(latest["base_state"], latest["joint_states"], self.joint_index)
                targets = conversions.targets(
                    latest["trunk_target"], latest["end_effector_target"], latest["swing_foot_targets"], self.leg_names
                )
            except InvalidInputError as error:
                problem = str(error)
        if problem:
            return self.controller.hold(state, problem)
        if not self.posture_initialized:  # the posture task keeps the posture the robot started in
            self.controller.posture_reference = state.joint_positions.copy()
            self.posture_initialized = True
        return self.controller.step(state, targets)
