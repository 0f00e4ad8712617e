"""The `base_estimator` node: a thin ROS shell around BaseEstimator.

Subscribes `imu/data` (sensor_msgs/Imu, the IMU's axes; orientation not used), `joint_states`
(the driver's: positions, velocities and efforts of the 24 joints, any order) and
`swing_foot_targets` (the planner's contact schedule). Publishes `base_state`
(nav_msgs/Odometry of base_link in odom, pose and twist covariances; parameter
`base_state_topic`) after every IMU sample once started, and `diagnostics` (`base_estimator:
state`: OK, or ERROR with the reasons while the estimate is invalid; the counters) at
`diagnostics_rate`, and `estimation/foot_contacts` (curtainbot_msgs/FootContacts: the feet
detected standing and their loads) at every change of contact. An invalid estimate is still
published, with its covariances inflated to 1e6 so that no consumer mistakes it for a good
one (the WBC holds on it, a Rejection of base_state's `base_position_sigma`).
Message stamps are the time base (the simulation's with use_sim_time).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState

from curtainbot_estimation.base_estimator import BaseEstimate, BaseEstimator
from curtainbot_estimation.estimation_config import load_estimation_config
from curtainbot_estimation.sensor_messages import JointOrder, contact_schedule, imu_sample, prism_fix
from curtainbot_model.config import default_config_path, load_robot_config
from curtainbot_msgs.msg import FootContacts, SwingFootTargets
from curtainbot_ros_tools.node_process import ros_process, spin_until_stopped
from curtainbot_ros_tools.source_monitor import SourceMonitor
from curtainbot_ros_tools.unique_name import claim_unique_node_name

INVALID_VARIANCE = 1.0e6  # [m^2], [rad^2] on the diagonal of an invalid estimate's covariances
CONTACTS_PERIOD = 0.1  # [s] estimation/foot_contacts at least this often (and at every change)


def default_estimation_config_path() -> Path:
    """config/estimation.yaml in the source tree, else as installed in share/curtainbot_estimation/config."""
    source_tree = Path(__file__).resolve().parents[3] / "config" / "estimation.yaml"
    if source_tree.is_file():
        return source_tree
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory("curtainbot_estimation")) / "config" / "estimation.yaml"


class EstimatorNode(Node):
    def __init__(self, *, context=None, parameter_overrides: dict | None = None) -> None:
        super().__init__("base_estimator", context=context)
        overrides = parameter_overrides or {}
        for name, default in (
            ("estimation_config", ""),
            ("robot_config", ""),
            ("start_x", 0.0),
            ("start_y", 0.0),
            ("start_yaw", 0.0),
            ("base_state_topic", "base_state"),
            ("diagnostics_rate", 10.0),
        ):
            self.declare_parameter(name, overrides.get(name, default))

        def value(name: str):
            return self.get_parameter(name).value

        config = load_estimation_config(value("estimation_config") or default_estimation_config_path())
        robot = load_robot_config(value("robot_config") or default_config_path())
        self.joint_order = JointOrder(robot.joint_names)
        start = (value("start_x"), value("start_y"), value("start_yaw"))
        self.estimator = BaseEstimator(config, robot, start_xy_yaw=start)
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self.odometry_pub = self.create_publisher(Odometry, value("base_state_topic"), qos)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, "diagnostics", 10)
        self.create_subscription(Imu, "imu/data", self.imu_callback, qos)
        self.create_subscription(JointState, "joint_states", self.joint_states_callback, qos)
        self.create_subscription(SwingFootTargets, "swing_foot_targets", self.schedule_callback, qos)
        self.create_subscription(PointStamped, "total_station/prism", self.fix_callback, qos)
        self.create_subscription(PointStamped, "total_station/suction_prism", self.suction_prism_callback, qos)
        self.suction_prism_pub = self.create_publisher(PointStamped, "estimation/suction_prism", qos)
        self.contacts_pub = self.create_publisher(FootContacts, "estimation/foot_contacts", qos)
        self.contacts = FootContacts()
        self.contacts.header.frame_id = "odom"
        self.contacts_sent: tuple[tuple[bool, ...], float] | None = None  # (in_contact, stamp) last published
        self.create_timer(1.0 / value("diagnostics_rate"), self.publish_diagnostics)
        self.odometry = Odometry()
        self.odometry.header.frame_id, self.odometry.child_frame_id = "odom", "base_link"
        self.rejected_messages = 0
        self.last_reason = ""
        self.sources = SourceMonitor(self, ("imu/data", "joint_states"))

    # Callbacks -----------------------------------------------------------------------------
    def imu_callback(self, msg: Imu) -> None:
        try:
            stamp, gyro, accel = imu_sample(msg)
        except ValueError as error:
            self._reject(str(error))
            return
        self.estimator.on_imu(stamp, gyro, accel)
        estimate = self.estimator.estimate(stamp)
        if estimate is not None:
            self.odometry_pub.publish(fill_odometry(self.odometry, estimate, msg.header.stamp))

    def joint_states_callback(self, msg: JointState) -> None:
        try:
            stamp, *arrays = self.joint_order.arrays(msg)
            self.estimator.on_joints(stamp, *arrays)
        except ValueError as error:
            self._reject(str(error))
            return
        self._publish_contacts(stamp, msg.header.stamp)

    def _publish_contacts(self, stamp: float, header_stamp) -> None:
        """The contact state when it changes (stamped with the joint state it was detected on)
        and at least every CONTACTS_PERIOD: the classification is exact from the messages, at a
        fraction of the joint states' rate."""
        in_contact = tuple(bool(c) for c in self.estimator.contact.in_contact)
        sent = self.contacts_sent
        if sent is not None and sent[0] == in_contact and 0.0 <= stamp - sent[1] < CONTACTS_PERIOD:
            return
        self.contacts_sent = in_contact, stamp
        self.contacts.header.stamp = header_stamp
        self.contacts.in_contact = list(in_contact)
        self.contacts.load = [float(f) for f in self.estimator.last_support]
        self.contacts_pub.publish(self.contacts)

    def schedule_callback(self, msg: SwingFootTargets) -> None:
        self.estimator.on_schedule(contact_schedule(msg))

    def fix_callback(self, msg: PointStamped) -> None:
        try:
            self.estimator.on_fix(*prism_fix(msg))
        except ValueError as error:
            self._reject(str(error))

    def suction_prism_callback(self, msg: PointStamped) -> None:
        """The suction frame's prism carried from map to odom for the planner's docking (the
        estimator owns map -> odom), with the measurement's stamp."""
        try:
            _, point = prism_fix(msg)
        except ValueError as error:
            self._reject(str(error))
            return
        out = PointStamped()
        out.header.stamp, out.header.frame_id = msg.header.stamp, "odom"
        out.point.x, out.point.y, out.point.z = (float(v) for v in self.estimator.odom_point(point))
        self.suction_prism_pub.publish(out)

    # Helpers -------------------------------------------------------------------------------
    def _reject(self, reason: str) -> None:
        self.rejected_messages += 1
        self.last_reason = reason
        self.get_logger().warning(f"rejected: {reason}", throttle_duration_sec=5.0)

    def publish_diagnostics(self) -> None:
        estimator = self.estimator
        now = self.get_clock().now().nanoseconds * 1e-9
        estimate = estimator.estimate(now) if estimator.last_imu is not None else None
        status = DiagnosticStatus(name="base_estimator: state", hardware_id="base_link")
        if estimate is None:
            status.level, status.message = DiagnosticStatus.WARN, "starting: standing still for the IMU's levelling"
        elif estimate.valid:
            status.level, status.message = DiagnosticStatus.OK, "valid"
        else:
            status.level, status.message = DiagnosticStatus.ERROR, "invalid: " + "; ".join(estimate.problems)
        update = estimator.last_update
        values = {
            **{k: str(v) for k, v in estimator.counts.items()},
            "rejected_messages": str(self.rejected_messages),
            "last_rejection": self.last_reason,
            "in_contact": "".join("1" if c else "0" for c in estimator.ekf.in_contact),
            "foot_nis": " ".join(f"{x:.1f}" for x in update.nis) if update is not None else "",
            "last_fix_nis": f"{estimator.last_fix_nis:.1f}",
        }
        if estimate is not None:
            values["position_sigma_m"] = f"{np.sqrt(np.max(np.diag(estimate.pose_covariance)[:3])):.4f}"
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.diagnostics_pub.publish(msg)


def fill_odometry(msg: Odometry, estimate: BaseEstimate, stamp) -> Odometry:
    """`msg` (header frames set) filled with the estimate; an invalid one's covariances inflated."""
    msg.header.stamp = stamp
    p, o = msg.pose.pose.position, msg.pose.pose.orientation
    p.x, p.y, p.z = (float(v) for v in estimate.position)
    quaternion = pin.Quaternion(estimate.rotation)
    o.x, o.y, o.z, o.w = float(quaternion.x), float(quaternion.y), float(quaternion.z), float(quaternion.w)
    v, w = msg.twist.twist.linear, msg.twist.twist.angular
    v.x, v.y, v.z = (float(x) for x in estimate.linear_velocity)
    w.x, w.y, w.z = (float(x) for x in estimate.angular_velocity)
    pose_covariance, twist_covariance = estimate.pose_covariance, estimate.twist_covariance
    if not estimate.valid:
        pose_covariance = pose_covariance + INVALID_VARIANCE * np.eye(6)
        twist_covariance = twist_covariance + INVALID_VARIANCE * np.eye(6)
    msg.pose.covariance = pose_covariance.reshape(-1).tolist()
    msg.twist.covariance = twist_covariance.reshape(-1).tolist()
    return msg


def main(args: list[str] | None = None) -> int:
    with ros_process(args) as stop:
        node = EstimatorNode()
        try:
            claim_unique_node_name(node)  # before it acts: a second estimator refuses to start
            spin_until_stopped(node, stop)
        finally:
            node.destroy_node()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
