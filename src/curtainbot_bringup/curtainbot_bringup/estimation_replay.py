"""The base estimator re-run over a recorded bag: its IMU, joint-state and contact-schedule
messages in the order the recorder received them (the order the node took them in), with
another estimation config if given, judged against the bag's truth as a run is judged. For
tuning the estimator on a run without re-running the machine, and for a machine's bags with a
reference (a total station's track) recorded as the truth.

    estimation_replay runs/<run>/curtainbot_<time> [--estimation-config my.yaml]
"""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np
from nav_msgs.msg import Odometry

from curtainbot_bags.bag_reader import Bag, TopicData, read_bag
from curtainbot_bags.exceptions import BagsError
from curtainbot_bringup.estimation_metrics import ESTIMATE, TRUTH, estimation_summary
from curtainbot_estimation.base_estimator import BaseEstimator, EstimatorConfig
from curtainbot_estimation.estimation_config import EstimationConfigError, load_estimation_config
from curtainbot_estimation.estimator_node import default_estimation_config_path, fill_odometry
from curtainbot_estimation.sensor_messages import JointOrder, contact_schedule, imu_sample, prism_fix
from curtainbot_model.config import RobotConfig, default_config_path, load_robot_config

IMU, JOINTS, SCHEDULE, FIX = "/imu/data", "/joint_states", "/swing_foot_targets", "/total_station/prism"


def start_pose(truth: TopicData) -> tuple[float, float, float]:
    """x, y, heading of the truth's first sample: odom's origin, as the scenario gave it."""
    first = truth.messages[0].pose.pose
    o = first.orientation
    return first.position.x, first.position.y, math.atan2(2 * (o.w * o.z + o.x * o.y), 1 - 2 * (o.y**2 + o.z**2))


def replay(
    bag: Bag, config: EstimatorConfig, robot: RobotConfig, start: tuple[float, float, float], *, with_fix: bool = True
) -> TopicData:
    """The estimates, one per IMU sample once started, as the node would have published them
    (without the total station's fixes when not `with_fix`: the odometry alone)."""
    estimator = BaseEstimator(config, robot, start_xy_yaw=start)
    joints = JointOrder(robot.joint_names)
    events = []
    for topic in (IMU, JOINTS, SCHEDULE, FIX) if with_fix else (IMU, JOINTS, SCHEDULE):
        data = bag.get(topic)
        if data is None and topic in (IMU, JOINTS):
            raise BagsError(f"{bag.path}: no {topic} to replay")
        if data is not None:
            events += [(int(t), topic, m) for t, m in zip(data.log_time_ns, data.messages, strict=True)]
    events.sort(key=lambda event: event[0])
    times, estimates = [], []
    for log_time, topic, msg in events:
        try:
            if topic == IMU:
                stamp, gyro, accel = imu_sample(msg)
                estimator.on_imu(stamp, gyro, accel)
                estimate = estimator.estimate(stamp)
                if estimate is not None:
                    odometry = Odometry()
                    odometry.header.frame_id, odometry.child_frame_id = "odom", "base_link"
                    estimates.append(fill_odometry(odometry, estimate, msg.header.stamp))
                    times.append(log_time)
            elif topic == JOINTS:
                estimator.on_joints(*joints.arrays(msg))
            elif topic == FIX:
                estimator.on_fix(*prism_fix(msg))
            else:
                estimator.on_schedule(contact_schedule(msg))
        except ValueError:
            continue  # the node rejects it alike
    return TopicData(ESTIMATE, "nav_msgs/msg/Odometry", np.asarray(times, dtype=np.int64), estimates, lambda m: m)


def unaided_summary(bag: Bag, robot: RobotConfig) -> dict | None:
    """The run's bag replayed without the fix, judged against its truth (None without sensors)."""
    truth = bag.get(TRUTH)
    if truth is None or bag.get(IMU) is None or bag.get(JOINTS) is None:
        return None
    config = load_estimation_config(default_estimation_config_path())
    estimates = replay(bag, config, robot, start_pose(truth), with_fix=False)
    return estimation_summary({TRUTH: truth, ESTIMATE: estimates})


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="estimation_replay", description=__doc__.split("\n\n")[0])
    parser.add_argument("bag", help="a run's bag (directory or .mcap)")
    parser.add_argument("--estimation-config", help="default: config/estimation.yaml")
    parser.add_argument("--no-fix", action="store_true", help="leave the total station's fixes out")
    args = parser.parse_args(argv)
    try:
        config = load_estimation_config(args.estimation_config or default_estimation_config_path())
        bag = read_bag(args.bag, topics=(IMU, JOINTS, SCHEDULE, FIX, TRUTH))
        truth = bag.get(TRUTH)
        if truth is None:
            raise BagsError(f"{args.bag}: no {TRUTH} to judge the estimate against")
        robot = load_robot_config(default_config_path())
        estimates = replay(bag, config, robot, start_pose(truth), with_fix=not args.no_fix)
    except (BagsError, EstimationConfigError, OSError) as error:
        print(f"estimation_replay: {error}", file=sys.stderr)
        return 2
    print(json.dumps(estimation_summary({TRUTH: truth, ESTIMATE: estimates}), indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
