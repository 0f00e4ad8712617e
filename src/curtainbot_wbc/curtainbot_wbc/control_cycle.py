"""One cycle of the wbc node from its latest input messages, without ROS: missing inputs,
stale or future stamps, frames other than odom and a base_state whose covariance disowns it
hold, the messages become the core's state and targets, the posture reference is the
posture of the first usable cycle, then the controller steps. The node runs it on its
timer; curtainbot_bags' regression re-runs it over a bag's recorded inputs."""

from __future__ import annotations

from collections.abc import Mapping

from curtainbot_wbc import conversions
from curtainbot_wbc.controller import WbcCommand, WholeBodyController
from curtainbot_wbc.exceptions import InvalidInputError
from curtainbot_wbc.plausibility import Rejection, estimate_violation, frame_violation, stamp_violation

INPUTS = ("trunk_target", "end_effector_target", "swing_foot_targets", "joint_states", "base_state")
FRAMED_INPUTS = ("trunk_target", "end_effector_target", "swing_foot_targets", "base_state")  # header.frame_id odom


class ControlCycle:
    def __init__(self, controller: WholeBodyController) -> None:
        self.controller = controller
        self.leg_names = tuple(leg.name for leg in controller.robot.legs)
        self.joint_index = conversions.JointStateIndex(controller.robot.joint_names)
        self.posture_initialized = False

    def input_problem(self, latest: Mapping[str, object], now: float) -> str | Rejection:
        """Why the inputs cannot be used this cycle ('' when they can): a missing input, or
        the Rejection of a stamp (stale or ahead) or frame; `now` [s] on the clock of the
        inputs' stamps."""
        stale_timeout = self.controller.config.stale_timeout
        limits = self.controller.limits
        for topic in INPUTS:
            msg = latest.get(topic)
            if msg is None:
                return f"no {topic} received yet"
            age = now - conversions.stamp_seconds(msg.header.stamp)
            rejection = stamp_violation(topic, age, stale_timeout, limits.max_future_stamp)
            if rejection is None and topic in FRAMED_INPUTS:
                rejection = frame_violation(topic, msg.header.frame_id, limits.frame_id)
            if rejection is None and topic == "base_state":
                rejection = estimate_violation(limits, msg.pose.covariance)
            if rejection is not None:
                return rejection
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
        if isinstance(problem, Rejection):
            return self.controller.hold(state, str(problem), rejection=problem)
        if problem:
            return self.controller.hold(state, problem)
        if not self.posture_initialized:  # the posture task keeps the posture the robot started in
            self.controller.posture_reference = state.joint_positions.copy()
            self.posture_initialized = True
        return self.controller.step(state, targets)
