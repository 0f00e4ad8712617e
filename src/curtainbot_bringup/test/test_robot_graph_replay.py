"""The robot graph on recorded sensor messages, with no simulation: the graph of the robot's
PC (the driver on a virtual bus, as there is no CAN here, and on the bag's clock) gets the IMU
and the joint states of a recorded standing start (tests/data/standing_sensors, see its
README) and nothing else but the operator's start pose (odom's origin: the bag's first true pose).
The estimator must produce a valid base_state where the machine stood (the bag's ground
truth, not replayed) and the WBC must leave its hold and control."""

from __future__ import annotations

import dataclasses
import subprocess
from pathlib import Path

import numpy as np
import pytest
from ament_index_python.packages import get_package_prefix
from nav_msgs.msg import Odometry
from process_helpers import stop_process, wait_for_text
from ros_helpers import spin_until

from curtainbot_bags.bag_reader import read_bag
from curtainbot_bringup.graph import Graph, apply_overrides, robot_graph
from curtainbot_bringup.graph_probe import wait_for_nodes
from curtainbot_bringup.runner import GraphRunner
from curtainbot_msgs.msg import WbcStatus

pytestmark = [pytest.mark.ros, pytest.mark.timeout(240)]

BAG = Path(__file__).parent / "data" / "standing_sensors"
SENSORS = ("/clock", "/imu/data", "/joint_states")  # what is replayed: the machine's measurements
TRUTH = "/base_state"  # in the bag for judging only
UP_TIMEOUT = 90.0  # [s] a bound, not an expectation (a loaded 2-core machine)
RATE = 0.5  # the replay at half speed: the graph's timers run on the bag's clock either way


def on_the_bags_clock(graph: Graph) -> Graph:
    """Every process of the graph with use_sim_time (the replayed /clock)."""
    processes = tuple(
        dataclasses.replace(p, parameters={**p.parameters, "use_sim_time": True}) for p in graph.processes
    )
    return dataclasses.replace(graph, processes=processes)


def test_the_robot_graph_estimates_and_controls_on_recorded_sensor_messages(tmp_path, probe) -> None:
    node, executor = probe
    truth = read_bag(BAG)[TRUTH]
    x, y = (float(truth.field(f"pose.pose.position.{a}")[0]) for a in "xy")
    w, z = (float(truth.field(f"pose.pose.orientation.{a}")[0]) for a in "wz")
    yaw = 2.0 * np.arctan2(z, w)
    start = [f"base_estimator.start_x={x}", f"base_estimator.start_y={y}", f"base_estimator.start_yaw={yaw}"]
    graph = apply_overrides(on_the_bags_clock(robot_graph()), ["hydraulics_driver.interface=virtual", *start])
    states: list[Odometry] = []
    modes: list[int] = []
    node.create_subscription(Odometry, "base_state", states.append, 100)
    node.create_subscription(WbcStatus, "wbc_status", lambda m: modes.append(m.mode), 100)
    replay_bag = Path(get_package_prefix("curtainbot_bags")) / "lib" / "curtainbot_bags" / "replay_bag"
    with GraphRunner(graph, log_dir=tmp_path, echo=False) as runner:
        missing = wait_for_nodes(node, ["hydraulics_driver", "base_estimator", "wbc", "planner"], UP_TIMEOUT)
        assert not missing, f"not up: {missing}"
        assert wait_for_text(tmp_path / "wbc.log", "wbc at", UP_TIMEOUT), "the WBC did not finish its start-up"
        arguments = ["--clock", "--rate", str(RATE), "--delay", "1.0", "--wait-for-subscribers", "30"]
        replay = subprocess.Popen(
            [str(replay_bag), str(BAG), *arguments, "--topics", *SENSORS],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        try:
            spin_until(executor, lambda: runner.check() or replay.poll() is not None, 120.0)  # check: the graph runs
            spin_until(executor, lambda: False, 0.5)  # what is still in flight
        finally:
            stop_process(replay, timeout=10.0, kill_timeout=5.0)
        log = replay.stdout.read() if replay.stdout else ""
        assert replay.returncode == 0, log
    runner.stop()
    assert states, "no base_state from the recorded sensor messages"
    valid = [s for s in states if s.pose.covariance[0] < 1.0e3]
    assert len(valid) > 0.8 * len(states), f"{len(valid)} of {len(states)} estimates valid"
    last = valid[-1]
    stamp = last.header.stamp.sec + 1e-9 * last.header.stamp.nanosec
    index = int(np.searchsorted(truth.stamp(), stamp))
    true_position = np.array([truth.field(f"pose.pose.position.{a}")[min(index, len(truth) - 1)] for a in "xyz"])
    p = last.pose.pose.position
    np.testing.assert_allclose([p.x, p.y, p.z], true_position, atol=0.005)  # where the machine stood
    assert WbcStatus.MODE_CONTROLLING in modes, f"the WBC never left its hold: modes {sorted(set(modes))}"
