"""The CAN log the real hydraulics driver writes (its can_log_file, python-can ASC) next to
its simulated machine on the virtual bus: every cylinder's set-points are found, and their
command-to-feedback times are what the protocol's 200 Hz feedback allows."""

from __future__ import annotations

import itertools
import time

import numpy as np
import pytest
from rclpy.executors import SingleThreadedExecutor
from ros_helpers import spin_until
from sensor_msgs.msg import JointState

from curtainbot_bags.can_log import command_to_feedback, find_can_log, read_can_log
from curtainbot_hydraulics.driver_config import DriverConfig
from curtainbot_hydraulics.driver_node import HydraulicsDriverNode
from curtainbot_hydraulics.simulated_machine import SimulatedMachineNode
from curtainbot_msgs.msg import JointCommand
from curtainbot_ros_tools.lifecycle_client import LifecycleClient

_runs = itertools.count()


@pytest.mark.ros
@pytest.mark.timeout(60)
def test_the_drivers_log_gives_every_cylinders_timing(ros_context, robot, tmp_path) -> None:
    import rclpy

    run = next(_runs)
    channels = [f"bags_{run}_{name}" for name in ("legs_left", "legs_right", "arm")]
    log = tmp_path / "can.asc"
    machine = SimulatedMachineNode(context=ros_context, config=DriverConfig(channels=tuple(channels)))
    driver = HydraulicsDriverNode(
        "bags_hydraulics_driver",  # not the graphs' name: a node of this process is not one of a later test's graph
        context=ros_context,
        parameter_overrides={  # supervision with room for a loaded machine, as the driver's own tests
            "channels": channels,
            "can_log_file": str(log),
            "heartbeat_timeout": 0.3,
            "feedback_timeout": 0.3,
            "command_timeout": 0.5,
        },
        steady_clock=lambda: machine.controller.time,  # a stalled executor holds both back alike
    )
    driver.configure_or_raise()
    probe = rclpy.create_node("bags_probe", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    for node in (machine, driver, probe):
        executor.add_node(node)
    states: list[JointState] = []
    probe.create_subscription(JointState, "joint_states", states.append, 10)
    commands = probe.create_publisher(JointCommand, "joint_commands", 10)

    def command() -> None:
        if states:
            msg = JointCommand(name=list(robot.joint_names), position=list(states[0].position))
            msg.header.stamp = probe.get_clock().now().to_msg()
            commands.publish(msg)

    probe.create_timer(0.005, command)  # the WBC's part, at 200 Hz
    try:
        assert spin_until(executor, lambda: bool(states), 5.0)
        lifecycle = LifecycleClient(probe, "/bags_hydraulics_driver")
        assert spin_until(executor, lifecycle.is_ready, 5.0)
        future = lifecycle.change_state("activate")  # the operator's enable
        assert spin_until(executor, future.done, 5.0) and future.result().success
        assert spin_until(executor, lambda: driver.core.machine.label == "ENABLED/ACTIVE", 5.0)
        started = time.time()
        spin_until(executor, lambda: False, 1.0)
    finally:
        driver.hold_and_close()  # closes the log
        executor.shutdown()
        for node in (probe, driver, machine):
            node.destroy_node()

    assert find_can_log(tmp_path / "bag") == log  # beside the run's bag directory
    frames = read_can_log(log)
    # On the system clock, as the bag's log time (an ASC file keeps times relative to its header
    # date, so the first frame read back can sit on either side of `started`).
    assert abs(frames.timestamp[0] - started) < 10.0
    timing = command_to_feedback(frames, len(robot.cylinders))
    assert sorted(timing) == list(range(30))
    latency = np.concatenate([t.latency[t.setpoint_time > started] for t in timing.values()])
    # Every frame on the log's one time base, in order (python-can once wrote a frame older than
    # its first as epoch time). How often the streams came is the executor's speed, not the log's
    # behaviour: both run at 200 Hz nominally, and at 9 Hz on a 2-core machine running three test
    # suites; the bound only says that they are streams.
    for name in ("feedback_period", "setpoint_period"):
        periods = np.concatenate([getattr(t, name) for t in timing.values()])
        assert np.all(periods >= 0.0) and np.mean(periods) < 1.0, (name, np.percentile(periods, [0, 50, 100]))
    assert frames.timestamp.max() < time.time()
    assert np.all(latency[np.isfinite(latency)] > 0.0) and np.isfinite(latency).mean() > 0.9
    # The definition, by brute force for one cylinder: the first feedback after each set-point.
    setpoints = frames.timestamp[frames.frame_id == 0x200 + 5]
    feedback = frames.timestamp[frames.frame_id == 0x300 + 5]
    expected = [min((f - s for f in feedback if f > s), default=np.nan) for s in setpoints]
    np.testing.assert_array_equal(timing[5].latency, expected)
    np.testing.assert_array_equal(timing[5].setpoint_period, np.diff(setpoints))
    np.testing.assert_array_equal(timing[5].feedback_period, np.diff(feedback))
