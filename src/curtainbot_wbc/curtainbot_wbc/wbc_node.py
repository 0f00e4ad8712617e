"""The `wbc` node: the whole-body controller at a fixed rate.

Subscribes to the planner's targets (trunk_target, end_effector_target,
swing_foot_targets) and the state (joint_states, base_state); publishes joint_commands
every cycle, wbc_status at status_rate (and when a hold starts or ends), diagnostics at
2 Hz. Inputs that are missing, stale (stamp older than
stale_timeout on the node's clock, sim time included, or ahead of it by more than
plausibility.max_future_stamp), invalid or implausible (config/wbc.yaml `plausibility`)
hold the last safe posture; the reason is logged once per episode (a WARN when it starts,
an INFO when it ends) and reported on wbc_status (mode, fallback_reason) and diagnostics.
The solve itself never produces a non-finite command (the core falls back).
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from curtainbot_model.config import default_config_path, load_robot_config
from curtainbot_msgs.msg import EndEffectorTarget, JointCommand, SwingFootTargets, TrunkTarget, WbcStatus
from curtainbot_ros_tools.node_process import ros_process, spin_until_stopped
from curtainbot_ros_tools.source_monitor import SourceMonitor
from curtainbot_ros_tools.unique_name import claim_unique_node_name
from curtainbot_wbc import conversions
from curtainbot_wbc.config import default_wbc_config_path, load_wbc_config
from curtainbot_wbc.control_cycle import INPUTS, ControlCycle
from curtainbot_wbc.controller import CommandMode, WholeBodyController
from curtainbot_wbc.exceptions import WbcError


class WbcNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__("wbc", **kwargs)
        robot_path = self.declare_parameter("robot_config", "").value or str(default_config_path())
        wbc_path = self.declare_parameter("wbc_config", "").value or str(default_wbc_config_path())
        self.robot = load_robot_config(Path(robot_path))
        config = load_wbc_config(Path(wbc_path))
        rate = float(self.declare_parameter("rate", config.rate).value)
        stale = float(self.declare_parameter("stale_timeout", config.stale_timeout).value)
        if rate <= 0.0 or stale <= 0.0:
            raise WbcError(f"rate ({rate}) and stale_timeout ({stale}) must be positive")
        self.config = dataclasses.replace(config, rate=rate, stale_timeout=stale)
        self.controller = WholeBodyController(self.robot, self.config)
        self.cycle = ControlCycle(self.controller)
        self.leg_names = self.cycle.leg_names
        self.weights = {name: gains.weight for name, gains in self.config.tasks.items()}
        self.latest: dict[str, object] = dict.fromkeys(INPUTS)
        qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
        for topic, message_type in zip(
            INPUTS, (TrunkTarget, EndEffectorTarget, SwingFootTargets, JointState, Odometry)
        ):
            self.create_subscription(message_type, topic, lambda msg, t=topic: self.latest.__setitem__(t, msg), qos)
        self.command_publisher = self.create_publisher(JointCommand, "joint_commands", qos)
        self.status_publisher = self.create_publisher(WbcStatus, "wbc_status", qos)
        self.diagnostics_publisher = self.create_publisher(DiagnosticArray, "diagnostics", 10)
        self._episode: tuple = ()  # what the node is holding for; () while controlling
        self._diagnostics_every = max(1, round(rate / 2.0))  # 2 Hz, and at every change of episode
        self._status_every = max(1, round(rate / min(self.config.status_rate, rate)))
        self._cycle = 0
        self.create_timer(1.0 / rate, self.control_callback)
        self.get_logger().info(f"wbc at {rate:.0f} Hz, levels {self.config.levels}, backend {self.config.backend}")
        self.sources = SourceMonitor(self, INPUTS)  # warns when an input has a second publisher

    def control_callback(self) -> None:
        now_msg = self.get_clock().now().to_msg()
        command = self.cycle.run(self.latest, conversions.stamp_seconds(now_msg))
        changed = self._report_episode(command)
        self.command_publisher.publish(conversions.joint_command(command, self.robot.joint_names, now_msg))
        if changed or self._cycle % self._status_every == 0:
            self._publish_status(command, now_msg)
        self._cycle += 1
        if changed or self._cycle % self._diagnostics_every == 0:
            self._publish_diagnostics(command, now_msg)

    def _publish_status(self, command, now_msg) -> None:
        self.status_publisher.publish(
            conversions.wbc_status(
                command,
                self.leg_names,
                self.config.levels,
                self.weights,
                self.controller.friction,
                self.controller.failed_solves,
                now_msg,
            )
        )

    def _report_episode(self, command) -> bool:
        """Log a hold once when it starts (a new episode: another mode or another broken
        plausibility limit) and once when it ends; True on a change."""
        episode = episode_key(command)
        changed = episode != self._episode
        if changed and episode:
            self.get_logger().warning(f"holding the last safe posture: {command.fallback_reason}")
        elif changed:
            self.get_logger().info("inputs valid again: controlling")
        self._episode = episode
        return changed

    def _publish_diagnostics(self, command, stamp) -> None:
        status = DiagnosticStatus(name="wbc: control", hardware_id="curtainbot")
        failed = any(not level.solved for level in command.levels)
        if command.fallback_active:
            status.level, status.message = DiagnosticStatus.WARN, command.fallback_reason
        elif failed:
            status.level, status.message = DiagnosticStatus.WARN, "a lower priority level failed and was dropped"
        else:
            status.level, status.message = DiagnosticStatus.OK, "controlling"
        status.values = [
            KeyValue(key="cycle_time_s", value=f"{command.cycle_time:.6f}"),
            KeyValue(key="failed_solves", value=str(self.controller.failed_solves)),
            KeyValue(key="support_margin_m", value=f"{command.support_margin:.4f}"),
            KeyValue(key="mode", value=command.mode.name),
        ]
        if command.rejection is not None:
            status.values += [
                KeyValue(key="rejected_input", value=command.rejection.input),
                KeyValue(key="rejected_limit", value=command.rejection.limit),
            ]
        array = DiagnosticArray()
        array.header.stamp = stamp
        array.status = [status]
        self.diagnostics_publisher.publish(array)


def episode_key(command) -> tuple:
    """() while controlling; else the mode and, for a broken plausibility limit, its input and
    limit (the reason's text changes every cycle with the values, the key does not)."""
    if command.mode == CommandMode.CONTROLLING:
        return ()
    rejection = command.rejection
    return (command.mode,) if rejection is None else (command.mode, rejection.input, rejection.limit)


def main(args: list[str] | None = None) -> int:
    with ros_process(args) as stop:
        node = WbcNode()
        try:
            claim_unique_node_name(node)  # before it acts: a second wbc refuses to start
            spin_until_stopped(node, stop)
        finally:
            node.destroy_node()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
