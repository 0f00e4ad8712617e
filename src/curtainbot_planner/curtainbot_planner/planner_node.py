"""The `planner` node: action servers, state inputs and the 100 Hz target stream.

A thin shell around `MotionPlanner`. One plan runs at a time, on a local plan clock
(node clock minus an offset); the timer samples it at `rate` and publishes trunk_target,
end_effector_target and swing_foot_targets. The goal callback rejects at once what needs no
planning (a second goal, no fresh state, a moving robot); an accepted goal is then planned
and validated at every sample while the robot holds, and an unreachable or unstable one
ends there, before anything moves, with the reason in the result's message ("... goal
rejected: ...") and on `diagnostics`. Cancel, stale state and phase timeouts replace the running plan by a
smooth stop planned from its current state, so the targets never step. Without a fresh
base_state the node holds: it starts nothing and keeps publishing the plan's rest state.

Supervision (the ROS-free cores `machine_health`, `goal_supervision`, `release_gate`): the
plan clock runs only while the machine follows (driver_status ENABLED and active without a
fault, wbc_status CONTROLLING, both fresh); otherwise the plan pauses, its targets frozen at
rest, and the goal aborts after health.abort_timeout with the panel held. The gripper is the
driver's: the node calls its `suction` service (on at pick, off only when the release gate
grants it) and waits for driver_status.gripper to confirm.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import threading
import time
from dataclasses import dataclass

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PointStamped, Twist
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool

from curtainbot_model.config import default_config_path, load_robot_config
from curtainbot_msgs.action import InstallPanel, TurnInPlace, WalkTo
from curtainbot_msgs.msg import DriverStatus, EndEffectorTarget, Fault, SwingFootTargets, TrunkTarget, WbcStatus
from curtainbot_planner import conversions
from curtainbot_planner.docking_correction import DockingCorrection
from curtainbot_planner.exceptions import PlannerError
from curtainbot_planner.goal_progress import InstallProgress, TurnProgress, WalkProgress
from curtainbot_planner.goal_supervision import HealthSupervisor, InstallationSupervisor, PhaseMeasurement
from curtainbot_planner.installation_task import TaskType
from curtainbot_planner.machine_health import DriverReport, GripperReport, WbcReport, machine_problem
from curtainbot_planner.motion_planner import MotionPlanner, PlannedMotion
from curtainbot_planner.payload_estimate import carried_payload_mass
from curtainbot_planner.planner_config import (
    PlannerConfig,
    flatten_planner_config,
    planner_config_from_dict,
    unflatten_parameters,
)
from curtainbot_planner.rotations import angle_between, yaw_of
from curtainbot_planner.target_sampling import WholeBodyPlan
from curtainbot_ros_tools.node_process import ProcessStop, ros_process, spin_until_stopped
from curtainbot_ros_tools.source_monitor import SourceMonitor
from curtainbot_ros_tools.unique_name import claim_unique_node_name

CMD_VEL_REPLAN_PERIOD = 0.5  # [s] cmd_vel re-plans at most this often
PLANNING_POLL_PERIOD = 0.05  # [s] a goal being planned checks for cancel and shutdown this often
FAULT_KINDS = {getattr(Fault, n): n.removeprefix("KIND_") for n in dir(Fault) if n.startswith("KIND_")}
ACTION_TYPES = {"turn_in_place": TurnInPlace, "walk_to": WalkTo, "install_panel": InstallPanel}
ACTIONS = {"turn": "turn_in_place", "walk": "walk_to", "install": "install_panel"}  # goal kind -> action


@dataclass
class Stamped:
    value: object
    stamp: float  # [s] node clock


@dataclass
class ActiveGoal:
    kind: str  # the action's name until planned, then "turn", "walk", "install"
    motion: PlannedMotion | None
    request: object
    abort_reason: str = ""
    stopping: bool = False
    walking: bool = False
    install: InstallationSupervisor | None = None  # installation: phases, gripper, release gate
    held: bool = False  # ended while the machine was not following: the plan stays frozen
    last_refusal: str = ""  # the release gate's current refusal ("" while it grants or is not asked)


class PlannerNode(Node):
    def __init__(self, stop: ProcessStop | None = None, **kwargs) -> None:
        """`stop`: the process's stop (node_process): the goals being executed end when it is set."""
        super().__init__("planner", **kwargs)
        self._process_stop = stop or ProcessStop()
        defaults = flatten_planner_config(PlannerConfig())
        for name, value in defaults.items():
            self.declare_parameter(name, value)
        self.config = self._config_from_parameters({})
        self.robot = load_robot_config(default_config_path())
        self.planner = MotionPlanner(self.robot, self.config)
        self.leg_names = [leg.name for leg in self.robot.legs]
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self._lock = threading.RLock()
        self._plan: WholeBodyPlan | None = None
        self._offset = 0.0  # [s] node time of plan time 0
        self._goal: ActiveGoal | None = None
        self._pending: ActiveGoal | None = None
        self._pending_start = None
        self._reserved = False
        self._base: Stamped | None = None
        self._tilt_std = math.inf  # [rad] the estimate's roll / pitch uncertainty with _base
        self._arm: Stamped | None = None
        self._wbc: Stamped | None = None
        self._wbc_report: WbcReport | None = None
        self._driver: DriverReport | None = None
        self._effort: Stamped | None = None  # arm_1..manip_3 efforts [N m]
        self._health = HealthSupervisor(self.config.health.abort_timeout)
        self._frozen = False  # a plan held after the machine stopped following (no goal)
        self._last_tick: float | None = None
        self._docking = DockingCorrection(self.config.docking_correction)
        self._docking_refused = False
        self._planning: threading.Thread | None = None
        self._last_command_time = -math.inf
        self._last_event = "waiting for base_state"
        self._level = DiagnosticStatus.WARN

        self.trunk_publisher = self.create_publisher(TrunkTarget, "trunk_target", 10)
        self.ee_publisher = self.create_publisher(EndEffectorTarget, "end_effector_target", 10)
        self.feet_publisher = self.create_publisher(SwingFootTargets, "swing_foot_targets", 10)
        self.diagnostics_publisher = self.create_publisher(DiagnosticArray, "diagnostics", 10)
        inputs = ReentrantCallbackGroup()
        self.create_subscription(Odometry, "base_state", self.base_state_callback, 10, callback_group=inputs)
        self.create_subscription(JointState, "joint_states", self.joint_states_callback, 10, callback_group=inputs)
        self.create_subscription(WbcStatus, "wbc_status", self.wbc_status_callback, 10, callback_group=inputs)
        self.create_subscription(
            PointStamped, "estimation/suction_prism", self.suction_prism_callback, 10, callback_group=inputs
        )
        self.create_subscription(
            DriverStatus,
            "driver_status",
            self.driver_status_callback,
            QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE),
            callback_group=inputs,
        )
        self.suction_client = self.create_client(SetBool, "suction", callback_group=ReentrantCallbackGroup())
        self.create_subscription(
            Twist, "cmd_vel", self.cmd_vel_callback, 10, callback_group=MutuallyExclusiveCallbackGroup()
        )
        self.create_timer(1.0 / self.config.rate, self.timer_callback, callback_group=MutuallyExclusiveCallbackGroup())
        self.create_timer(1.0, self.diagnostics_callback, callback_group=MutuallyExclusiveCallbackGroup())
        actions = ReentrantCallbackGroup()
        for action_type, name in ((TurnInPlace, "turn_in_place"), (WalkTo, "walk_to"), (InstallPanel, "install_panel")):
            ActionServer(
                self,
                action_type,
                name,
                execute_callback=self.execute_callback,
                goal_callback=lambda request, n=name: self.goal_callback(n, request),
                cancel_callback=self.cancel_callback,
                callback_group=actions,
            )
        self.sources = SourceMonitor(self, ("cmd_vel", "base_state", "joint_states", "wbc_status", "driver_status"))

    # Parameters ------------------------------------------------------------------------
    def _config_from_parameters(self, changes: dict) -> PlannerConfig:
        flat = {name: self.get_parameter(name).value for name in flatten_planner_config(PlannerConfig())}
        flat.update(changes)
        return planner_config_from_dict(unflatten_parameters({k: v for k, v in flat.items()}))

    def _on_set_parameters(self, parameters) -> SetParametersResult:
        changes = {p.name: p.value for p in parameters if p.name != "use_sim_time"}
        if not changes:
            return SetParametersResult(successful=True)
        if self._goal is not None or self._reserved:
            return SetParametersResult(successful=False, reason="a goal is running; set parameters when idle")
        try:
            config = self._config_from_parameters(changes)
        except (PlannerError, ValueError, TypeError) as error:
            return SetParametersResult(successful=False, reason=str(error))
        self.config = config
        self.planner = MotionPlanner(self.robot, config)
        with self._lock:
            self._docking = DockingCorrection(config.docking_correction)
        return SetParametersResult(successful=True)

    # Time and state --------------------------------------------------------------------
    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _fresh(self, stamped: Stamped | None) -> bool:
        return stamped is not None and self.now() - stamped.stamp <= self.config.state_timeout

    def base_state_callback(self, message: Odometry) -> None:
        try:
            position, rotation = conversions.base_pose_from_odometry(message)
        except ValueError as error:
            self._report(DiagnosticStatus.WARN, f"base_state rejected: {error}")
            return
        if message.header.frame_id and message.header.frame_id != conversions.WORLD_FRAME:
            self._report(DiagnosticStatus.WARN, f"base_state rejected: frame {message.header.frame_id!r} is not odom")
            return
        stamp = message.header.stamp.sec + message.header.stamp.nanosec * 1e-9
        self._base = Stamped((position, rotation), stamp)
        self._tilt_std = conversions.tilt_std_from_odometry(message)

    def joint_states_callback(self, message: JointState) -> None:
        names = self.planner.model.arm_joint_names
        index = {n: i for i, n in enumerate(message.name)}
        if not all(n in index for n in names):
            return  # a partial joint_states message without the arm
        values = np.array([message.position[index[n]] for n in names])
        if not np.all(np.isfinite(values)):
            self._report(DiagnosticStatus.WARN, "joint_states rejected: non-finite arm positions")
            return
        stamp = message.header.stamp.sec + message.header.stamp.nanosec * 1e-9
        self._arm = Stamped(values, stamp)
        if len(message.effort) == len(message.name):
            effort = np.array([message.effort[index[n]] for n in names])
            if np.all(np.isfinite(effort)):
                self._effort = Stamped(effort, stamp)

    def suction_prism_callback(self, message: PointStamped) -> None:
        """The suction frame's prism measured in odom (the total station's fix, carried to odom
        by the estimator), stamped when measured."""
        if message.header.frame_id != conversions.WORLD_FRAME:
            frame = message.header.frame_id
            self._report(DiagnosticStatus.WARN, f"suction_prism rejected: frame {frame!r} is not odom")
            return
        point = np.array([message.point.x, message.point.y, message.point.z])
        if not np.all(np.isfinite(point)):
            self._report(DiagnosticStatus.WARN, "suction_prism rejected: non-finite position")
            return
        with self._lock:
            self._docking.on_fix(message.header.stamp.sec + message.header.stamp.nanosec * 1e-9, point)

    def wbc_status_callback(self, message: WbcStatus) -> None:
        now = self.now()
        self._wbc = Stamped(float(message.support_margin), now)
        self._wbc_report = WbcReport(int(message.mode), now)

    def driver_status_callback(self, message: DriverStatus) -> None:
        g = message.gripper
        gripper = GripperReport(bool(g.suction_on), bool(g.holding), bool(g.panel_present), float(g.vacuum))
        faults = tuple((FAULT_KINDS.get(f.kind, f"kind {f.kind}"), str(f.source)) for f in message.faults)
        with self._lock:
            if self._driver is not None and gripper.holding != self._driver.gripper.holding:
                model = self._model_ee()
                if gripper.holding and model is not None:
                    self._docking.grasped(model[1])
                else:
                    self._docking.released()
            self._driver = DriverReport(int(message.state), bool(message.active), faults, gripper, self.now())

    def _machine_problem(self, now: float) -> str:
        return machine_problem(self._driver, self._wbc_report, now, self.config.health.status_timeout)

    def _gripper(self, now: float) -> GripperReport | None:
        driver = self._driver
        if driver is None or now - driver.received > self.config.health.status_timeout:
            return None
        return driver.gripper

    def _arm_joints(self) -> np.ndarray:
        return self._arm.value if self._fresh(self._arm) else self.planner.model.carry_joint_positions

    def _model_ee(self) -> tuple[np.ndarray, np.ndarray] | None:
        """ee_link in odom by the nominal model on the estimated base and the measured joints."""
        if not (self._fresh(self._base) and self._fresh(self._arm)):
            return None
        position, rotation = self._base.value
        return self.planner.model.ee_pose_in_world(position, rotation, self._arm.value)

    def _measured_ee(self) -> tuple[np.ndarray, np.ndarray] | None:
        """ee_link in odom as measured: the model's, corrected by the suction prism's fixes and
        by where the held panel sits on the cup (the ee_link that would put a nominally held
        panel where this one is)."""
        model = self._model_ee()
        if model is None:
            return None
        return model[0] + self._docking.error + self._docking.panel_offset(model[1]), model[1]

    def _report(self, level: bytes, event: str) -> None:
        self._level, self._last_event = level, event
        if level == DiagnosticStatus.OK:
            self.get_logger().info(event)
        else:
            self.get_logger().warning(event)
        self.diagnostics_callback()

    # Target stream ---------------------------------------------------------------------
    def _plan_time(self) -> float:
        return self.now() - self._offset

    def timer_callback(self) -> None:
        clock_now = self.get_clock().now()
        now = clock_now.nanoseconds * 1e-9
        with self._lock:
            if self._plan is None:
                if not self._fresh(self._base):
                    return  # nothing to hold yet: no targets without a state
                position, rotation = self._base.value
                start = self.planner.standing_start(0.0, position[0], position[1], yaw_of(rotation), self._arm_joints())
                self._plan, self._offset = self.planner.plan_stand(start), now
                self._report(DiagnosticStatus.OK, "holding the measured pose")
            dt = 0.0 if self._last_tick is None else max(now - self._last_tick, 0.0)
            self._last_tick = now
            frozen = self._supervise_health(now, dt)
            t = now - self._offset
            if not frozen:
                moving = self._plan.kind not in ("stand", "stop") and not self._plan.ended(t)
                if moving and not self._fresh(self._base):
                    self._stop(t, "base_state is stale: stopping smoothly and holding")
                elif moving and self._goal is not None and self._goal.install is not None and not self._goal.stopping:
                    self._monitor_phases(self._goal, t, now)
                    t = now - self._offset
            sample = self._plan.sample(t)
            if frozen:
                sample = sample.at_rest()
            sample = self._docked_on_the_measurement(sample, now, dt)
        stamp = clock_now.to_msg()  # the sample's own time
        self.trunk_publisher.publish(conversions.trunk_target_message(sample, stamp))
        self.ee_publisher.publish(conversions.end_effector_target_message(sample, stamp))
        self.feet_publisher.publish(conversions.swing_foot_targets_message(sample, stamp, self.leg_names))

    def _docked_on_the_measurement(self, sample, now: float, dt: float):
        """The sample with its end-effector target shifted by the model's error measured at the
        suction prism (docking_correction); one WARN per episode of a refused correction."""
        model = self._model_ee()
        if model is not None:
            self._docking.record_model(self._base.stamp, model[0], model[1], self._tilt_std)
        shift = self._docking.update(now, dt, sample.end_effector.rotation)
        if self._docking.refused != self._docking_refused:
            self._docking_refused = self._docking.refused
            if self._docking.refused:
                self._report(
                    DiagnosticStatus.WARN, "docking correction refused: the measured error is beyond its bound"
                )
        if not shift.any():
            return sample
        end_effector = dataclasses.replace(sample.end_effector, position=sample.end_effector.position - shift)
        return dataclasses.replace(sample, end_effector=end_effector)

    def _supervise_health(self, now: float, dt: float) -> bool:
        """Pause the plan while the machine is not following (True: the targets are frozen).

        Supervised: a goal (also while it stops) and any moving plan (cmd_vel). Health lost
        for health.abort_timeout ends the goal with the plan frozen where it stopped; it
        stays frozen until the machine follows again (an operator's enable of the driver),
        then a smooth stop from that state brings it to rest.
        """
        goal = self._goal
        moving = self._plan.kind != "stand" and not self._plan.ended(now - self._offset)
        if goal is None and not moving and not self._frozen:
            self._health = HealthSupervisor(self.config.health.abort_timeout)
            return False
        problem = self._machine_problem(now)
        if goal is None and self._frozen:
            if problem:
                self._offset += dt
                return True
            self._frozen = False
            self._plan = self.planner.plan_stop(self._plan, now - self._offset, self._arm_joints())
            self._report(DiagnosticStatus.OK, "the machine follows again: bringing the held plan to rest smoothly")
            return False
        if goal is not None and goal.held:
            self._offset += dt
            return True
        step = self._health.update(now, problem, self._gripper(now))
        what = f"{goal.kind} goal" if goal is not None else f"{self._plan.kind} plan"
        if step.lost:
            self._report(DiagnosticStatus.WARN, f"{what} paused: the machine is not following ({step.lost})")
        if step.regained:
            self._report(DiagnosticStatus.OK, f"{what} resumed: the machine follows again")
        if not step.paused:
            return False
        self._offset += dt
        if step.abort:
            if goal is not None:
                goal.held = True
                goal.stopping = True
                goal.abort_reason = goal.abort_reason or step.abort
            else:
                self._frozen = True
            self._report(DiagnosticStatus.WARN, step.abort)
        return True

    def _stop(self, t: float, reason: str, payload_mass: float | None = None) -> None:
        """Replace the running plan by a smooth stop from its state at plan time t."""
        self._plan = self.planner.plan_stop(self._plan, t, self._arm_joints(), payload_mass)
        if self._goal is not None and not self._goal.stopping:
            self._goal.stopping = True
            self._goal.abort_reason = self._goal.abort_reason or reason
        self._report(DiagnosticStatus.WARN, reason)

    def diagnostics_callback(self) -> None:
        with self._lock:
            kind = "none" if self._plan is None else self._plan.kind
            values = {
                "plan": kind,
                "goal": "none" if self._goal is None else self._goal.kind,
                "base_state_fresh": self._fresh(self._base),
                "joint_states_fresh": self._fresh(self._arm),
                "machine": self._machine_problem(self.now()) or "following",
                "paused": self._health.lost_since is not None or self._frozen,
                "release_gate": "" if self._goal is None else self._goal.last_refusal,
                "rate_hz": self.config.rate,
                "docking_error_mm": " ".join(f"{1e3 * v:.2f}" for v in self._docking.error),
                "docking_shift_mm": " ".join(f"{1e3 * v:.2f}" for v in self._docking.applied),
                "docking_fixes": self._docking.fixes,
                "docking_tilt_settled": self._docking.tilt_settled,
                "panel_on_cup_mm": " ".join(f"{1e3 * v:.2f}" for v in self._docking.on_cup),
            }
        message = DiagnosticArray()
        message.header.stamp = self.get_clock().now().to_msg()
        message.status = [conversions.diagnostic_status(self._level, self._last_event, values)]
        self.diagnostics_publisher.publish(message)

    # cmd_vel ---------------------------------------------------------------------------
    def cmd_vel_callback(self, message: Twist) -> None:
        try:
            velocity = conversions.planar_velocity_from_twist(message)
        except ValueError as error:
            self._report(DiagnosticStatus.WARN, f"cmd_vel rejected: {error}")
            return
        with self._lock:
            if self._goal is not None or self._reserved or self._plan is None or self._frozen:
                self.get_logger().warning(
                    "cmd_vel ignored: an action goal is running or no state yet", throttle_duration_sec=2.0
                )
                return
            if not self._fresh(self._base):
                self.get_logger().warning("cmd_vel ignored: base_state is stale", throttle_duration_sec=2.0)
                return
            problem = self._machine_problem(self.now())
            if problem:
                self.get_logger().warning(
                    f"cmd_vel ignored: the machine is not following ({problem})", throttle_duration_sec=2.0
                )
                return
            if self.now() - self._last_command_time < CMD_VEL_REPLAN_PERIOD:
                return
            self._last_command_time = self.now()
            t = self._plan_time()
            start = self.planner.start_from(self._plan, t, self._arm_joints())
            world = conversions.heading_frame_velocity_to_world(velocity, start.trunk.yaw)
            try:
                motion = self.planner.plan_velocity(start, world)
            except PlannerError as error:
                self._report(DiagnosticStatus.WARN, f"cmd_vel refused: {error}")
                return
            self._plan = motion.plan  # same plan clock: continuous with the running plan

    # Actions ---------------------------------------------------------------------------
    def goal_callback(self, action: str, request) -> GoalResponse:
        with self._lock:
            if self._goal is not None or self._reserved:
                self._report(DiagnosticStatus.WARN, f"{action} goal rejected: another motion goal is running")
                return GoalResponse.REJECT
            if self._plan is None or not self._fresh(self._base):
                self._report(DiagnosticStatus.WARN, f"{action} goal rejected: no fresh base_state")
                return GoalResponse.REJECT
            if self._frozen:
                self._report(
                    DiagnosticStatus.WARN, f"{action} goal rejected: the plan is held until the machine follows again"
                )
                return GoalResponse.REJECT
            if self._plan.kind != "stand" and not self._plan.ended(self._plan_time()):
                self._report(DiagnosticStatus.WARN, f"{action} goal rejected: the robot is moving (cmd_vel)")
                return GoalResponse.REJECT
            if self._planning is not None and self._planning.is_alive():
                self._report(DiagnosticStatus.WARN, f"{action} goal rejected: a cancelled goal is still being planned")
                return GoalResponse.REJECT
            problem = self._machine_problem(self.now())
            if problem:
                self._report(DiagnosticStatus.WARN, f"{action} goal rejected: the machine is not following ({problem})")
                return GoalResponse.REJECT
            self._reserved = True
            sample = self._plan.sample(self._plan_time())
        with self._lock:
            self._pending = ActiveGoal(
                action, None, request, walking=bool(getattr(request, "walk_while_installing", False))
            )
            self._pending_start = sample
        return GoalResponse.ACCEPT

    def _plan_goal(self, action: str, request, start) -> tuple[PlannedMotion, str]:
        if action == "turn_in_place":
            return self.planner.plan_turn(start, float(request.angle)), "turn"
        if action == "walk_to":
            if request.goal.header.frame_id not in ("", conversions.WORLD_FRAME):
                raise ValueError(f"goal frame {request.goal.header.frame_id!r} is not odom")
            position, rotation = conversions.pose_from_message(request.goal.pose)
            return self.planner.plan_walk_to(start, position[:2], yaw_of(rotation)), "walk"
        if request.panel_target.header.frame_id not in ("", conversions.WORLD_FRAME):
            raise ValueError(f"panel target frame {request.panel_target.header.frame_id!r} is not odom")
        if request.task_type not in tuple(TaskType):
            raise ValueError(
                f"task_type {request.task_type} is not one of {[f'{t.value} ({t.name})' for t in TaskType]}"
            )
        if not self._fresh(self._arm):
            raise ValueError("no fresh joint_states: the arm's pose is unknown")
        position, rotation = conversions.pose_from_message(request.panel_target.pose)
        walk = conversions.planar_velocity_from_twist(request.walk_velocity) if request.walk_while_installing else None
        motion = self.planner.plan_installation(
            start,
            TaskType(request.task_type),
            position,
            rotation,
            float(request.panel_mass),
            walk,
            angle_adjustment=conversions.vector_from_message(request.angle_adjustment, "angle_adjustment"),
        )
        return motion, "install"

    def cancel_callback(self, goal_handle) -> CancelResponse:
        return CancelResponse.ACCEPT

    def _planned(self, goal_handle, goal: ActiveGoal, sample) -> str:
        """Plan the goal in a daemon thread (the robot keeps holding meanwhile) and wait for
        it, answering a cancel or a shutdown within PLANNING_POLL_PERIOD; "" when planned,
        else the reason it was not ("cancelled" on a cancel)."""
        action = goal.kind
        outcome: dict = {}

        def plan() -> None:
            try:
                start = self.planner.standing_start(
                    0.0,
                    sample.trunk.position[0],
                    sample.trunk.position[1],
                    sample.trunk.yaw,
                    self._arm_joints(),
                    z=sample.trunk.position[2],
                )
                outcome["motion"] = self._plan_goal(action, goal.request, start)
            except (PlannerError, ValueError) as error:
                outcome["error"] = f"{action} goal rejected: {error}"
            except Exception as error:  # reported in the result, never lost in a thread
                outcome["error"] = f"{action} goal failed in planning: {type(error).__name__}: {error}"

        thread = threading.Thread(target=plan, name=f"plan_{action}", daemon=True)
        self._planning = thread
        thread.start()
        while thread.is_alive():
            thread.join(PLANNING_POLL_PERIOD)
            if goal_handle.is_cancel_requested or not self._running():
                return "cancelled"
        if "error" in outcome:
            return outcome["error"]
        goal.motion, goal.kind = outcome["motion"]
        return ""

    def execute_callback(self, goal_handle):
        """Plan the accepted goal (the robot keeps holding meanwhile), then run it."""
        with self._lock:
            goal, sample, self._pending = self._pending, self._pending_start, None
        action = goal.kind
        reason = self._planned(goal_handle, goal, sample)
        if reason:
            with self._lock:
                self._reserved = False
            result = ACTION_TYPES[action].Result()
            result.success = False
            if reason == "cancelled":
                result.message = "cancelled while planning: nothing moved"
                self._report(DiagnosticStatus.OK, f"{action} goal {result.message}")
                goal_handle.canceled()
            else:
                result.message = reason
                self._report(DiagnosticStatus.WARN, reason)
                goal_handle.abort()
            return result
        self._report(
            DiagnosticStatus.OK,
            f"{action} goal planned: {goal.motion.plan.t_end:.1f} s, "
            f"min stability margin {goal.motion.report.min_stability_margin:.3f} m",
        )
        if goal.kind == "install":
            goal.install = InstallationSupervisor(
                goal.motion.plan.end_effector.phases,
                goal.walking,
                float(goal.request.panel_mass),
                self.config.release.max_carried_fraction,
            )
        with self._lock:
            self._goal, self._reserved = goal, False
            self._plan, self._offset = goal.motion.plan, self.now()
            self._health = HealthSupervisor(self.config.health.abort_timeout)
        progress = self._progress_of(goal)
        period = 1.0 / self.config.feedback_rate
        try:
            while self._running():
                time.sleep(period)
                with self._lock:
                    t = self._plan_time()
                    if goal_handle.is_cancel_requested and not goal.stopping:
                        self._stop(t, f"{goal.kind} goal cancelled: stopping smoothly")
                        goal.abort_reason = "cancelled"
                    plan = self._plan
                    sample = plan.sample(t)
                    errors = (
                        self._ee_errors(sample.end_effector.position, sample.end_effector.rotation)
                        if goal.kind == "install"
                        else (math.inf, math.inf)
                    )
                margin = self._wbc.value if self._fresh(self._wbc) else goal.motion.report.min_stability_margin
                done = plan.progress(t) if not goal.stopping else 1.0
                if goal.kind == "install":
                    fields = progress.feedback(sample.end_effector.phase, done, errors, margin)
                elif goal.kind == "turn":
                    if self._fresh(self._base):
                        position, rotation = self._base.value
                        progress.measure(position, yaw_of(rotation))
                    fields = progress.feedback(done, margin)
                else:
                    fields = progress.feedback(sample.trunk.position, done, margin)
                goal_handle.publish_feedback(ACTION_TYPES[ACTIONS[goal.kind]].Feedback(**fields))
                if goal.held or (plan.ended(t) and (self._fresh(self._base) or goal.stopping)):
                    break
            return self._finish(goal_handle, goal, progress)
        finally:
            with self._lock:
                self._goal = None
                if goal.held:
                    self._frozen = True  # frozen until the machine follows again
                elif self._plan is not None and self._plan.kind != "stand":
                    t = self._plan_time()
                    payload = self._plan.sample(t).end_effector.payload_mass  # a panel still held stays modelled
                    start = self.planner.start_from(self._plan, t, self._arm_joints())
                    self._plan = self.planner.plan_stand(start, payload)

    def _running(self) -> bool:
        """The process runs on: an execute callback's loop ends when it stops."""
        return rclpy.ok(context=self.context) and not self._process_stop.is_set()

    def _ee_errors(self, position: np.ndarray, rotation: np.ndarray) -> tuple[float, float]:
        measured = self._measured_ee()
        if measured is None:
            return math.inf, math.inf
        return float(np.linalg.norm(measured[0] - position)), angle_between(measured[1], rotation)

    def _monitor_phases(self, goal: ActiveGoal, t: float, now: float) -> None:
        """Step the installation's supervisor with this tick's measurements (the core decides;
        here: measure, call the driver's suction service, hold the plan clock, stop)."""
        supervisor = goal.install
        phase = supervisor.phase
        if phase is None:
            return
        sample = self._plan.sample(t)
        carried = None
        if phase.name == "release" and self._fresh(self._effort) and self._fresh(self._base) and self._fresh(self._arm):
            try:
                carried = carried_payload_mass(
                    self.planner.model, self._base.value[1], self._arm.value, self._effort.value
                )
            except ValueError:
                carried = None
        measured = PhaseMeasurement(
            self._ee_errors(*phase.end_pose()),
            self._ee_errors(sample.end_effector.position, sample.end_effector.rotation),
            self._gripper(now),
            carried,
            self._machine_problem(now),
        )
        step = supervisor.step(t, measured)
        if step.request_suction is not None:
            self._request_suction(goal, step.request_suction)
        if step.refusal and not goal.last_refusal:  # one WARN per refusal episode (its numbers change)
            self._report(DiagnosticStatus.WARN, f"release waiting: {step.refusal}")
        elif goal.last_refusal and step.request_suction is False:
            self._report(DiagnosticStatus.OK, "release granted")
        goal.last_refusal = step.refusal
        if step.stop:
            payload = None  # the plan's payload at t
            if phase.name == "release" and supervisor.suction_requested is not False:
                # the WBC models what the arm really carries (the panel, less what the mount took)
                panel = float(goal.request.panel_mass)
                payload = panel if carried is None else min(max(carried, 0.0), panel)
            self._stop(t, step.stop, payload)
        elif step.hold_at is not None:
            self._offset += t - step.hold_at  # hold the plan at this instant (every target at rest there)

    def _request_suction(self, goal: ActiveGoal, on: bool) -> None:
        """Ask the driver to switch the suction; its answer goes to the goal's supervisor."""
        what = "suction on" if on else "suction off (release)"
        if not self.suction_client.service_is_ready():
            goal.install.suction_answer(False, "the driver's suction service is not available")
            return
        self._report(DiagnosticStatus.OK, f"requesting {what}")
        future = self.suction_client.call_async(SetBool.Request(data=on))

        def answered(done) -> None:
            response = done.result()
            with self._lock:
                if response is None:
                    goal.install.suction_answer(False, "no answer from the suction service")
                else:
                    goal.install.suction_answer(bool(response.success), str(response.message))

        future.add_done_callback(answered)

    def _progress_of(self, goal: ActiveGoal):
        """The goal kind's feedback and result (goal_progress), from the measured start."""
        if goal.kind == "turn":
            position, rotation = self._base.value
            return TurnProgress(float(goal.request.angle), position, yaw_of(rotation), self.config.turn)
        if goal.kind == "walk":
            target, rotation = conversions.pose_from_message(goal.request.goal.pose)
            return WalkProgress(target, yaw_of(rotation), self.config.walk)
        dock = next(p for p in goal.motion.plan.end_effector.phases if p.name == "dock")
        return InstallProgress(dock.position_tolerance, dock.orientation_tolerance)

    def _finish(self, goal_handle, goal: ActiveGoal, progress):
        if goal.kind == "walk":
            position, rotation = self._base.value
            outcome = progress.result(position, yaw_of(rotation))
        elif goal.kind == "install":
            outcome = progress.result(goal.install.phase_errors.get("release"))
        else:
            outcome = progress.result()
        result = ACTION_TYPES[ACTIONS[goal.kind]].Result(**outcome.fields)
        if goal.abort_reason == "cancelled":
            result.success, result.message = False, "cancelled: stopped smoothly"
            goal_handle.canceled()
        elif goal.abort_reason:
            result.success, result.message = False, goal.abort_reason
            goal_handle.abort()
        elif outcome.success:
            result.success, result.message = True, ""
            goal_handle.succeed()
        else:
            result.success, result.message = False, outcome.message
            goal_handle.abort()
        self._report(
            DiagnosticStatus.OK if result.success else DiagnosticStatus.WARN,
            f"{goal.kind} goal finished: {'success' if result.success else result.message}",
        )
        return result


def main(args: list[str] | None = None) -> None:
    # Planning runs in Python beside the 100 Hz target timer: switch threads often enough
    # that the timer keeps its rate while a goal is being planned.
    sys.setswitchinterval(5e-4)
    with ros_process(args) as stop:
        node = PlannerNode(stop)
        try:
            claim_unique_node_name(node)  # before it acts: a second planner refuses to start (and accepts no goal)
            spin_until_stopped(node, stop, MultiThreadedExecutor(num_threads=4))
        finally:
            node.destroy_node()


if __name__ == "__main__":
    main()
