"""The `machine` process: the simulated machine and the hydraulics driver, two nodes on one executor.

python-can's `virtual` bus connects buses of one process only, so the simulated machine
(MuJoCo + the simulated motion controller) and the real driver node share a process; the
planner and the WBC run in their own processes over DDS, as on the robot.

Time: the simulation owns it. Every `publish_period` of physics it publishes /clock and
base_state; every node of the graph runs with use_sim_time, and the driver's own clock
(timeouts, watchdog, heartbeats) is the simulation's time too, so the graph behaves the
same at any real-time factor. The physics waits while the newest joint_commands is older
than `max_command_lag`, or the planner's newest end_effector_target older than
`max_target_lag` (once each has spoken): a starved WBC or planner process slows the run
down instead of leaving the machine without commands, as a real control cycle would not.
Each gate gives up after `lockstep_timeout` of wall clock without a new message (a dead WBC
or planner must not freeze the machine: the physics runs on at the real-time factor and the
driver's watchdog acts as on the robot) and comes back with the next message (a restarted
WBC); both logged once.

The panel follows the gripper of the simulated controller (PC_Gripper from the driver),
not the planner's end_effector_target. Its ground truth (what holds it: rack, suction,
mount) goes to /sim only: topic `sim/panel_holders` (std_msgs/String, latched, on change,
"free" or e.g. "suction,mount") and the `simulation` diagnostic. Fault injection for
scenarios: service `sim/vacuum_leak` (std_srvs/SetBool: true opens a leak in the cup).
The feet's ground truth: `sim/foot_positions` (PoseArray) and `sim/foot_contacts`
(curtainbot_msgs/FootContacts: each foot's normal contact force, standing above
TRUTH_CONTACT_LOAD), against which the estimator's contact detection is judged.

The IMU: `imu/data` (sensor_msgs/Imu, frame_id imu_link) at `imu.rate`, each sample
stamped with the sim time of the physics state it measured (so a message's stamp is up to a
publish period behind /clock), angular velocity and specific force in the IMU's axes with
the industrial MEMS errors of `ImuModel`; orientation unknown (orientation_covariance[0] =
-1), the other covariances diagonal: the white noise's per-sample variances (with the
quantisation's LSB^2 / 12). Its mounting
(imu_link in base_link) is config/sim.yaml's `imu.position` / `imu.rpy`; nothing publishes
it. One message, refilled per sample: this process is the graph's bottleneck.

The total station (`total_station` in config/sim.yaml): `total_station/prism`
(geometry_msgs/PointStamped, frame map = the world) stamped when measured, published when its
latency has passed; blocked sight and reflections as `TotalStation` draws them. A second
instrument (`suction_prism`) tracks a prism on the suction frame: `total_station/suction_prism`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PointStamped, Pose, PoseArray, PoseStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu
from std_msgs.msg import String
from std_srvs.srv import SetBool

from curtainbot_hydraulics.bus_layout import build_layout
from curtainbot_hydraulics.can_database import default_database_path
from curtainbot_hydraulics.codec import Codec
from curtainbot_hydraulics.driver_config import DriverConfig
from curtainbot_hydraulics.exceptions import HydraulicsError
from curtainbot_hydraulics.machine_host import MachineBuses, spin_with_driver
from curtainbot_model.config import default_config_path, load_robot_config
from curtainbot_msgs.msg import EndEffectorTarget, FootContacts, JointCommand
from curtainbot_sim.exceptions import SimError
from curtainbot_sim.lockstep import LockstepGate
from curtainbot_sim.machine import SimulatedMachine
from curtainbot_sim.scenarios import carry_arm_positions, config_file, initial_state, load_scenarios
from curtainbot_sim.sim_config import load_sim_config
from curtainbot_sim.total_station import TotalStation

TRUTH_CONTACT_LOAD = 1.0  # [N] a foot whose contacts carry less is not standing (the solver's residue)


def _stamp(seconds: float):
    from builtin_interfaces.msg import Time

    nanoseconds = round(seconds * 1e9)
    return Time(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


def _fill_pose(msg, position, quaternion_wxyz) -> None:
    msg.position.x, msg.position.y, msg.position.z = (float(v) for v in position)
    w, x, y, z = (float(v) for v in quaternion_wxyz)
    msg.orientation.w, msg.orientation.x, msg.orientation.y, msg.orientation.z = w, x, y, z


class SimulationNode(Node):
    """Steps the SimulatedMachine, moves its CAN frames, publishes time and ground truth."""

    def __init__(
        self, driver_config: DriverConfig, *, context=None, on_frames_sent: Callable[[], None] | None = None
    ) -> None:
        """on_frames_sent: called after each step's frames are on the bus and before the time is
        published (the driver takes its feedback in, so joint_states are as fresh as the clock)."""
        super().__init__("simulation", context=context)
        self.on_frames_sent = on_frames_sent
        sim_path = self.declare_parameter("sim_config", "").value or str(config_file("sim.yaml", "curtainbot_sim"))
        scenarios_path = self.declare_parameter("scenarios", "").value or str(
            config_file("scenarios.yaml", "curtainbot_sim")
        )
        scenario_name = self.declare_parameter("scenario", "stand").value
        robot_path = self.declare_parameter("robot_config", "").value or str(default_config_path())
        self.sim = load_sim_config(sim_path)
        scenarios = load_scenarios(scenarios_path)
        if scenario_name not in scenarios:
            raise SimError(
                f"unknown scenario {scenario_name!r}; {Path(scenarios_path).name} has {', '.join(scenarios)}"
            )
        scenario = scenarios[scenario_name]
        self.sim = self.sim.with_floor(scenario.floor)
        timing = self.sim.timing
        self.real_time_factor = float(self.declare_parameter("real_time_factor", timing.real_time_factor).value)
        self.max_command_lag = float(self.declare_parameter("max_command_lag", timing.max_command_lag).value)
        self.max_target_lag = float(self.declare_parameter("max_target_lag", timing.max_target_lag).value)
        self.lockstep_timeout = float(self.declare_parameter("lockstep_timeout", timing.lockstep_timeout).value)
        robot = load_robot_config(robot_path)
        codec = Codec.from_file(driver_config.dbc_file or default_database_path())
        layout = build_layout(driver_config.layout, robot.cylinder_names, driver_config.bitrate, driver_config.fd)
        self.machine = SimulatedMachine(
            robot,
            self.sim,
            codec,
            layout,
            initial_state(robot, scenario, carry_arm_positions()),
            with_panel=scenario.with_panel,
            mount=scenario.mount,
            feedback_rate=driver_config.feedback_rate,
        )
        self.buses = MachineBuses(driver_config)
        self.period = timing.publish_period
        self.truth_every = max(1, round(timing.ground_truth_period / self.period))
        self.steps = 0
        self.gates = {
            "joint_commands": LockstepGate(self.max_command_lag, self.lockstep_timeout),
            "end_effector_target": LockstepGate(self.max_target_lag, self.lockstep_timeout),
        }
        self.waits = 0  # steps deferred by the lag gates
        self.events: list[str] = []
        self._holders: tuple[str, ...] | None = None
        qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
        self.clock_pub = self.create_publisher(Clock, "/clock", 10)
        self.base_pub = self.create_publisher(Odometry, "base_state", qos)
        self.ee_pub = self.create_publisher(PoseStamped, "sim/ee_pose", 10)
        self.panel_pub = self.create_publisher(PoseStamped, "sim/panel_pose", 10)
        self.feet_pub = self.create_publisher(PoseArray, "sim/foot_positions", 10)
        self.contacts_pub = self.create_publisher(FootContacts, "sim/foot_contacts", 10)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, "diagnostics", 10)
        latched = QoSProfile(
            depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
        )
        self.holders_pub = self.create_publisher(String, "sim/panel_holders", latched)
        self.create_service(SetBool, "sim/vacuum_leak", self._vacuum_leak_callback)
        self.create_subscription(JointCommand, "joint_commands", self._command_callback, qos)
        self.create_subscription(EndEffectorTarget, "end_effector_target", self._target_callback, qos)
        self._odometry = Odometry()
        self._odometry.header.frame_id = "odom"
        self._odometry.child_frame_id = "base_link"
        # Every IMU sample counts (the estimator integrates them): a queue, not only the newest.
        imu_qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self.imu_pub = self.create_publisher(Imu, "imu/data", imu_qos)
        self._imu = self._imu_message()
        self.total_station = TotalStation(self.sim.total_station)
        self.prism_pub = self.create_publisher(PointStamped, "total_station/prism", 10)
        self.suction_station = TotalStation(self.sim.suction_prism)
        self.suction_prism_pub = self.create_publisher(PointStamped, "total_station/suction_prism", 10)
        self.wall_start = time.monotonic()
        self.sim_start = self.machine.time
        # Wall-clock timers: this node is the clock of the graph (use_sim_time would stall it).
        steady = rclpy.clock.Clock(clock_type=rclpy.clock.ClockType.STEADY_TIME)
        self.create_timer(self.period, self.step_callback, clock=steady)
        self.create_timer(1.0, self.diagnostics_callback, clock=steady)
        self.get_logger().info(
            f"scenario {scenario_name}: {scenario.description} (floor {self.sim.floor.kind}, "
            f"real-time factor at most {self.real_time_factor or 'unbounded'})"
        )
        self._publish(force_truth=True)

    # Inputs --------------------------------------------------------------------------------
    def _command_callback(self, msg: JointCommand) -> None:
        self._heard("joint_commands", msg)

    def _target_callback(self, msg: EndEffectorTarget) -> None:
        self._heard("end_effector_target", msg)  # only for the lag gate: the gripper switches the suction

    def _heard(self, topic: str, msg) -> None:
        if self.gates[topic].heard(msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec, time.monotonic()):
            self.get_logger().info(f"{topic} again: lockstep resumes")

    def _vacuum_leak_callback(self, request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        if self.machine.controller.gripper is None:
            response.success, response.message = False, "this machine has no gripper"
            return response
        self.machine.controller.inject_vacuum_leak(bool(request.data))
        response.success = True
        response.message = "vacuum leak open" if request.data else "vacuum leak closed"
        self.get_logger().warning(f"fault injection: {response.message}")
        return response

    # Stepping ------------------------------------------------------------------------------
    def _may_step(self) -> bool:
        now = self.machine.time
        if self.real_time_factor > 0.0:
            allowed = self.sim_start + (time.monotonic() - self.wall_start) * self.real_time_factor
            if now > allowed:
                return False
        wall = time.monotonic()
        for topic, gate in self.gates.items():
            if gate.gave_up(wall):
                self.get_logger().warning(
                    f"no {topic} for {gate.timeout:.1f} s of wall clock: physics runs on without lockstep"
                )
            if gate.waits(now, wall):
                self.waits += 1
                return False
        return True

    def step_callback(self) -> None:
        if not self._may_step():
            return
        self.buses.step(self.machine, self.period, self)
        if self.on_frames_sent is not None:
            self.on_frames_sent()
        self.steps += 1
        for event in self.machine.events[len(self.events) :]:
            self.events.append(event)
            self.get_logger().info(event)
        holders = self.machine.holders()
        if holders != self._holders:
            self._holders = holders
            self.holders_pub.publish(String(data=",".join(holders) or "free"))
        self._publish()

    def _imu_message(self) -> Imu:
        """The one imu/data message, with what never changes: frame, covariances, no orientation."""
        msg = Imu()
        msg.header.frame_id = "imu_link"
        msg.orientation_covariance[0] = -1.0  # sensor_msgs/Imu: no orientation estimate
        gyro_variance, accel_variance = (float(v) for v in self.machine.imu.variances())
        msg.angular_velocity_covariance[0] = msg.angular_velocity_covariance[4] = gyro_variance
        msg.angular_velocity_covariance[8] = gyro_variance
        msg.linear_acceleration_covariance[0] = msg.linear_acceleration_covariance[4] = accel_variance
        msg.linear_acceleration_covariance[8] = accel_variance
        return msg

    def _publish_imu(self) -> None:
        msg = self._imu
        stamp, rate, acceleration = msg.header.stamp, msg.angular_velocity, msg.linear_acceleration
        for sample in self.machine.take_imu_samples():
            stamp.sec, stamp.nanosec = divmod(round(sample.time * 1e9), 1_000_000_000)
            rate.x, rate.y, rate.z = sample.angular_velocity.tolist()
            acceleration.x, acceleration.y, acceleration.z = sample.linear_acceleration.tolist()
            self.imu_pub.publish(msg)

    def _publish_total_station(self) -> None:
        machine = self.machine
        self.total_station.sample(machine.time, machine.base_pose().position, machine.base_rotation(), self.period)
        self.suction_station.sample(machine.time, machine.ee_pose().position, machine.ee_rotation(), self.period)
        stations = ((self.total_station, self.prism_pub), (self.suction_station, self.suction_prism_pub))
        for station, publisher in stations:
            for fix in station.take_due(machine.time):
                msg = PointStamped()
                msg.header.stamp, msg.header.frame_id = _stamp(fix.stamp), "map"
                msg.point.x, msg.point.y, msg.point.z = (float(v) for v in fix.position)
                publisher.publish(msg)

    def _publish(self, force_truth: bool = False) -> None:
        machine = self.machine
        stamp = _stamp(machine.time)
        self.clock_pub.publish(Clock(clock=stamp))
        self._publish_imu()
        self._publish_total_station()
        odometry = self._odometry
        odometry.header.stamp = stamp
        base = machine.base_pose()
        _fill_pose(odometry.pose.pose, base.position, base.quaternion)
        linear, angular = machine.base_twist()
        twist = odometry.twist.twist
        twist.linear.x, twist.linear.y, twist.linear.z = (float(v) for v in linear)
        twist.angular.x, twist.angular.y, twist.angular.z = (float(v) for v in angular)
        self.base_pub.publish(odometry)
        if not force_truth and self.steps % self.truth_every:
            return
        for publisher, pose in ((self.ee_pub, machine.ee_pose()), (self.panel_pub, machine.panel_pose())):
            if pose is None:
                continue
            msg = PoseStamped()
            msg.header.stamp, msg.header.frame_id = stamp, "odom"
            _fill_pose(msg.pose, pose.position, pose.quaternion)
            publisher.publish(msg)
        feet = PoseArray()
        feet.header.stamp, feet.header.frame_id = stamp, "odom"
        for position, orientation in zip(machine.foot_positions(), machine.foot_orientations(), strict=True):
            pose = Pose()
            _fill_pose(pose, position, orientation)
            feet.poses.append(pose)
        self.feet_pub.publish(feet)
        contacts = FootContacts()
        contacts.header.stamp, contacts.header.frame_id = stamp, "odom"
        load = machine.foot_contact_forces()
        contacts.load = [float(f) for f in load]
        contacts.in_contact = [bool(f > TRUTH_CONTACT_LOAD) for f in load]
        self.contacts_pub.publish(contacts)

    def diagnostics_callback(self) -> None:
        wall = time.monotonic() - self.wall_start
        factor = (self.machine.time - self.sim_start) / wall if wall > 0 else 0.0
        status = DiagnosticStatus(name="simulation", hardware_id="mujoco", level=DiagnosticStatus.OK)
        status.message = f"sim time {self.machine.time:.2f} s, real-time factor {factor:.2f}"
        status.values = [
            KeyValue(key="sim_time", value=f"{self.machine.time:.3f}"),
            KeyValue(key="real_time_factor", value=f"{factor:.3f}"),
            KeyValue(key="command_lag_waits", value=str(self.waits)),
            KeyValue(key="suction", value=str(self.machine.suction)),
            KeyValue(key="panel_holders", value=",".join(self.machine.holders()) or "free"),
            KeyValue(key="vacuum", value=f"{self._vacuum():.0f}"),
            KeyValue(key="lockstep", value=self._lockstep_state()),
            KeyValue(key="panel_events", value="; ".join(self.events[-5:])),
        ]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = _stamp(self.machine.time)
        self.diagnostics_pub.publish(msg)

    def _vacuum(self) -> float:
        gripper = self.machine.controller.gripper
        return gripper.vacuum if gripper is not None else 0.0

    def _lockstep_state(self) -> str:
        return ", ".join(f"{topic}: {'given up' if gate.given_up else 'on'}" for topic, gate in self.gates.items())

    def destroy_node(self) -> None:
        self.buses.close()
        super().destroy_node()


def machine_nodes(context=None, **driver_arguments) -> tuple[Node, SimulationNode]:
    """The driver (on the simulation's clock) and the simulation, ready for one executor."""
    from curtainbot_hydraulics.driver_node import HydraulicsDriverNode

    simulation: list[SimulationNode] = []
    driver = HydraulicsDriverNode(
        context=context,
        steady_clock=lambda: simulation[0].machine.time if simulation else 0.0,
        command_clock=lambda: simulation[0].machine.time if simulation else 0.0,  # command stamps: sim time
        polled_buses=True,
        **driver_arguments,
    )
    try:
        driver.configure_or_raise()  # the machine's buses open; activating stays the operator's
        simulation.append(SimulationNode(driver.config, context=context, on_frames_sent=driver.take_feedback))
    except Exception:
        driver.hold_and_close()
        driver.destroy_node()
        raise
    return driver, simulation[0]


def main(args=None) -> None:
    """Console script `machine`: the simulated machine and the hydraulics driver in one executor."""
    spin_with_driver("machine", lambda nodes: nodes.extend(machine_nodes()), (HydraulicsError, SimError), args)


if __name__ == "__main__":
    main()
