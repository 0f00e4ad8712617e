"""The planner's facade: builds and validates whole-body plans for each kind of motion.

Every plan starts from the state the previous one is at (the trunk state, the feet, the
swings in progress and the end-effector sampled from the running plan), so the targets the
node publishes never step when a goal begins, is cancelled or is replaced. Every plan
except a stop is validated at every sample (`plan_validation`) before it is returned.

Leg-arm coordination: for an installation task the trunk's height and pitch are chosen
(`choose_trunk_posture`) so that the end-effector's key poses lie well inside the arm's
workspace with the trunk where the walk puts it at that moment; the trunk takes that
posture during the pick phase and the arm holds the panel's plan in odom while the legs
carry the trunk.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from curtainbot_model.config import RobotConfig
from curtainbot_model.exceptions import ModelError
from curtainbot_planner.end_effector_plan import (
    ArmMotionSegment,
    CarriedEndEffector,
    EndEffectorPlan,
    Phase,
    PoseSegment,
)
from curtainbot_planner.exceptions import InfeasibleGoalError, UnreachableGoalError
from curtainbot_planner.footholds import foothold_radius_max, footholds_in_world, nominal_footholds_in_heading_frame
from curtainbot_planner.gait import Gait
from curtainbot_planner.installation_task import TaskType, build_installation_phases
from curtainbot_planner.locomotion_plan import build_locomotion_plan
from curtainbot_planner.plan_validation import PlanReport, validate_plan
from curtainbot_planner.planner_config import PlannerConfig
from curtainbot_planner.quintic import PiecewiseQuintic, Quintic
from curtainbot_planner.rotations import rotation_from_rpy
from curtainbot_planner.swing_trajectory import SwingTrajectory
from curtainbot_planner.target_sampling import PlanSample, WholeBodyPlan
from curtainbot_planner.trunk_planner import (
    TrunkState,
    TrunkTrajectory,
    plan_trunk_stop,
    plan_trunk_to_pose,
    plan_trunk_velocity,
    speed_limits,
)
from curtainbot_planner.turning import plan_turn_in_place
from curtainbot_planner.whole_body_model import WholeBodyModel

MAX_PANEL_MASS_SLACK = 1e-9
PREFERRED_ARM_MARGIN = 0.05  # [rad] the first posture (nearest standing) with this arm margin wins
TRANSFER_PHASES = ("approach",)  # phases planned in the arm's joint space


@dataclass(frozen=True)
class PlanStart:
    """Where a new plan begins: sampled from the running plan (or a standing pose)."""

    t: float  # [s]
    trunk: TrunkState
    feet: list[np.ndarray]  # stance positions; for swinging legs their touch-down point
    swings_in_progress: dict[int, SwingTrajectory]
    arm_joint_positions: np.ndarray  # [rad]
    gait_start: float | None = None  # keep the gait's clock (cmd_vel re-plans)


@dataclass(frozen=True)
class PlannedMotion:
    plan: WholeBodyPlan
    report: PlanReport


class MotionPlanner:
    def __init__(self, robot: RobotConfig, config: PlannerConfig) -> None:
        self.robot = robot
        self.config = config
        self.model = WholeBodyModel(robot, config.arm)
        foot_radius = robot.legs[0].foot_radius
        self.nominal = nominal_footholds_in_heading_frame(robot, config.trunk.foothold_radius, foot_radius)
        self.foot_radius_max = foothold_radius_max(self.nominal)
        self.speed_limits = speed_limits(config.gait, self.foot_radius_max)

    # Starting points -------------------------------------------------------------------
    def standing_start(
        self, t: float, x: float, y: float, yaw: float, arm_q: np.ndarray | None = None, z: float | None = None
    ) -> PlanStart:
        """Standing at rest on the nominal footholds at planar pose (x, y, yaw)."""
        trunk = TrunkState.at_rest(x, y, yaw, self.config.trunk.standing_height if z is None else z)
        feet = list(footholds_in_world(self.nominal, np.array([x, y]), yaw, self.config.trunk.ground_height))
        arm = self.model.carry_joint_positions if arm_q is None else np.asarray(arm_q, dtype=float)
        return PlanStart(t, trunk, feet, {}, arm)

    def start_from(self, plan: WholeBodyPlan, t: float, arm_q: np.ndarray) -> PlanStart:
        """The state of a running plan at t, as the start of the next one."""
        sample = plan.sample(t)
        feet, swings = [], {}
        for leg, schedule in enumerate(plan.locomotion.legs):
            if sample.feet[leg].in_contact:
                feet.append(sample.feet[leg].position)
            else:
                swing = next(s for s in schedule.swings if s.t_lift <= t < s.t_touch)
                swings[leg] = swing
                feet.append(swing.touch_position)
        return PlanStart(t, sample.trunk, feet, swings, np.asarray(arm_q, dtype=float), plan.locomotion.gait.t_start)

    # Plans -----------------------------------------------------------------------------
    def _locomotion(self, trunk: TrunkTrajectory, start: PlanStart, t_motion_end: float | None = None):
        gait = Gait(self.config.gait, start.t if start.gait_start is None else start.gait_start)
        g = self.config.gait
        return build_locomotion_plan(
            trunk,
            gait,
            start.feet,
            self.nominal,
            self.config.trunk.ground_height,
            g.step_height,
            g.skip_step_below,
            start.swings_in_progress,
            t_motion_end,
        )

    def _carried(self, arm_q: np.ndarray, payload_mass: float = 0.0) -> CarriedEndEffector:
        p, r = self.model.ee_pose_in_base(arm_q)
        return CarriedEndEffector(p, r, payload_mass)

    def validate(self, plan: WholeBodyPlan, arm_q: np.ndarray, keep_samples: bool = False) -> PlanReport:
        return validate_plan(
            plan, self.model, self.config.stability.margin, self.config.rate, arm_q, keep_samples=keep_samples
        )

    def _finish(self, plan: WholeBodyPlan, start: PlanStart, keep_samples: bool) -> PlannedMotion:
        return PlannedMotion(plan, self.validate(plan, start.arm_joint_positions, keep_samples))

    def plan_stand(self, start: PlanStart, payload_mass: float = 0.0) -> WholeBodyPlan:
        """Hold the start state (at rest) with every foot in stance, carrying `payload_mass`
        [kg] on ee_link (a panel still held after an ended installation)."""
        trunk = plan_trunk_stop(start.trunk, start.t, 1e-3)
        return WholeBodyPlan(
            "stand", self._locomotion(trunk, start), self._carried(start.arm_joint_positions, payload_mass)
        )

    def plan_walk_to(
        self, start: PlanStart, goal_xy: np.ndarray, goal_yaw: float, keep_samples: bool = False
    ) -> PlannedMotion:
        """Walk base_link to (goal_xy [m], goal_yaw [rad]) in odom along a straight line,
        turning by the shortest way, and stand up to the standing height, level."""
        if not all(math.isfinite(v) for v in (*goal_xy, goal_yaw)):
            raise InfeasibleGoalError(f"walk goal ({goal_xy}, {goal_yaw}) is not finite")
        check_walk_distance(start.trunk.position[:2], goal_xy, self.config.walk.max_distance)
        delta_yaw = math.remainder(goal_yaw - start.trunk.yaw, 2.0 * math.pi)
        trunk = plan_trunk_to_pose(
            start.trunk,
            start.t,
            np.asarray(goal_xy, dtype=float),
            start.trunk.yaw + delta_yaw,
            self.config.gait,
            self.foot_radius_max,
            self.config.trunk.ramp_time,
            posture=np.array([self.config.trunk.standing_height, 0.0, 0.0]),
            posture_time=self.config.trunk.posture_time,
        )
        plan = WholeBodyPlan("walk", self._locomotion(trunk, start), self._carried(start.arm_joint_positions))
        return self._finish(plan, start, keep_samples)

    def plan_turn(self, start: PlanStart, angle: float, keep_samples: bool = False) -> PlannedMotion:
        """Fixed-point turn by `angle` [rad] (any size)."""
        trunk = plan_turn_in_place(
            start.trunk, start.t, angle, self.config.gait, self.foot_radius_max, self.config.trunk.ramp_time
        )
        plan = WholeBodyPlan("turn", self._locomotion(trunk, start), self._carried(start.arm_joint_positions))
        return self._finish(plan, start, keep_samples)

    def clamp_velocity(self, velocity: np.ndarray) -> tuple[np.ndarray, bool]:
        """Scale (vx, vy, wz) so that |v| / v_max + |wz| / w_max <= 1; report whether it clamped."""
        v_max, w_max = self.speed_limits
        usage = math.hypot(velocity[0], velocity[1]) / v_max + abs(velocity[2]) / w_max
        if usage <= 1.0:
            return np.asarray(velocity, dtype=float), False
        return np.asarray(velocity, dtype=float) / usage, True

    def plan_velocity(self, start: PlanStart, velocity: np.ndarray, keep_samples: bool = False) -> PlannedMotion:
        """Follow the planar velocity (vx, vy, wz) [m/s, rad/s in odom] for the command
        horizon, then stop: a cmd_vel that is not renewed brings the robot to rest."""
        velocity, _ = self.clamp_velocity(np.asarray(velocity, dtype=float))
        trunk = plan_trunk_velocity(
            start.trunk,
            start.t,
            velocity,
            self.config.trunk.velocity_command_horizon,
            self.config.trunk.ramp_time,
            posture=np.array([self.config.trunk.standing_height, 0.0, 0.0]),
            posture_time=self.config.trunk.posture_time,
        )
        plan = WholeBodyPlan("velocity", self._locomotion(trunk, start), self._carried(start.arm_joint_positions))
        return self._finish(plan, start, keep_samples)

    def plan_stop(
        self, plan: WholeBodyPlan, t: float, arm_q: np.ndarray, payload_mass: float | None = None
    ) -> WholeBodyPlan:
        """Bring a running plan to rest from its state at t in `stop_time` without a step:
        the trunk and a world-held end-effector decelerate, swings in progress land. The
        payload stays the plan's at t unless `payload_mass` [kg] says what ee_link carries."""
        start = self.start_from(plan, t, arm_q)
        stop_time = self.config.stop_time
        trunk = plan_trunk_stop(start.trunk, t, stop_time)
        locomotion = self._locomotion(trunk, start)
        if isinstance(plan.end_effector, EndEffectorPlan):
            ee = plan.end_effector.evaluate(t)
            segment = PoseSegment.stop(t, stop_time, ee)
            payload = ee.payload_mass if payload_mass is None else payload_mass
            phase = Phase("stop", segment, ee.suction_on, payload, math.inf, math.inf, math.inf)
            end_effector: EndEffectorPlan | CarriedEndEffector = EndEffectorPlan([phase])
        else:
            end_effector = plan.end_effector
        return WholeBodyPlan("stop", locomotion, end_effector)

    def plan_installation(
        self,
        start: PlanStart,
        task: TaskType,
        target_position: np.ndarray,
        target_rotation: np.ndarray,
        panel_mass: float,
        walk_velocity: np.ndarray | None = None,
        keep_samples: bool = False,
        angle_adjustment: np.ndarray | None = None,
    ) -> PlannedMotion:
        """Pick, lift, approach, (adjust,) align, dock, release, retract, the ee plan held in
        odom while the trunk follows `walk_velocity` (vx, vy, wz) [m/s, rad/s in odom]
        (None: stands). A non-zero `angle_adjustment` (odom rotation vector [rad]) is turned
        in the adjust phase at the approach standoff, onto the target orientation."""
        if not 0.0 <= panel_mass <= self.robot.payload_max_mass + MAX_PANEL_MASS_SLACK:
            raise InfeasibleGoalError(f"panel mass {panel_mass} kg is outside [0, {self.robot.payload_max_mass}] kg")
        if not (np.all(np.isfinite(target_position)) and np.all(np.isfinite(target_rotation))):
            raise InfeasibleGoalError("panel target is not finite")
        ee0 = self._carried(start.arm_joint_positions).evaluate(start.t, start.trunk)
        ee_plan = build_installation_phases(
            task,
            start.t,
            ee0.position,
            ee0.rotation,
            target_position,
            target_rotation,
            panel_mass,
            self.config.task,
            angle_adjustment,
        )
        return self._plan_with_world_end_effector("install", start, ee_plan, walk_velocity, keep_samples)

    def _plan_with_world_end_effector(
        self,
        kind: str,
        start: PlanStart,
        ee_plan: EndEffectorPlan,
        walk_velocity: np.ndarray | None,
        keep_samples: bool,
    ) -> PlannedMotion:
        trunk_cfg = self.config.trunk
        duration = ee_plan.t1 - start.t
        if walk_velocity is not None and np.any(np.asarray(walk_velocity) != 0.0):
            velocity, clamped = self.clamp_velocity(np.asarray(walk_velocity, dtype=float))
            if clamped:
                raise InfeasibleGoalError(
                    f"walk velocity {np.round(walk_velocity, 3).tolist()} exceeds the gait's limits "
                    f"({self.speed_limits[0]:.3f} m/s, {self.speed_limits[1]:.3f} rad/s)"
                )
            cruise = duration - 2.0 * trunk_cfg.ramp_time
            if cruise < 0.0:
                raise InfeasibleGoalError("the task is too short to ramp the walk up and down")
            planar = plan_trunk_velocity(start.trunk, start.t, velocity, cruise, trunk_cfg.ramp_time).planar
        else:
            planar = plan_trunk_stop(start.trunk, start.t, 1e-3).planar
        postures = self.choose_trunk_postures(planar, ee_plan, start)
        posture = self._posture_trajectory(start, ee_plan, [p for _, p, _ in postures])
        ee_plan = self._transfer_in_joint_space(ee_plan, planar, posture, postures, start)
        trunk = TrunkTrajectory(planar, posture)
        plan = WholeBodyPlan(kind, self._locomotion(trunk, start), ee_plan)
        return self._finish(plan, start, keep_samples)

    def _posture_trajectory(self, start: PlanStart, ee_plan: EndEffectorPlan, postures: list) -> PiecewiseQuintic:
        """Rest-to-rest posture changes phase by phase, in step with the end-effector's."""
        rates = start.trunk.posture_rates
        segments = []
        previous = (rates[0], rates[1], rates[2])
        zero = np.zeros(3)
        for phase, posture in zip(ee_plan.phases, postures):
            segments.append(Quintic.from_boundary(phase.t0, phase.t1 - phase.t0, *previous, posture, zero, zero))
            previous = (posture, zero, zero)
        return PiecewiseQuintic(segments)

    def _transfer_in_joint_space(self, ee_plan, planar, posture, postures, start: PlanStart) -> EndEffectorPlan:
        """Replace each transfer phase (TRANSFER_PHASES) by the arm's joint-space path between
        the IK solutions at its ends; the next phase starts where the transfer really ends."""
        phases = list(ee_plan.phases)
        arm_q = [start.arm_joint_positions] + [q for _, _, q in postures]
        for index, phase in enumerate(phases):
            if phase.name not in TRANSFER_PHASES:
                continue
            (p0, _, _), (p1, _, _) = planar.evaluate(phase.t0), planar.evaluate(phase.t1)
            base = PiecewiseQuintic([Quintic.rest_to_rest(phase.t0, phase.t1 - phase.t0, p0, p1)])
            segment = ArmMotionSegment(
                self.model, base, posture, arm_q[index], arm_q[index + 1], phase.t0, phase.t1 - phase.t0
            )
            phases[index] = dataclasses.replace(phase, segment=segment)
            if index > 0:  # the phase before ends exactly where the transfer starts
                before = phases[index - 1]
                p_start, r_start, *_ = before.segment.evaluate(before.t0)
                p_end, r_end, *_ = segment.evaluate(segment.t0)
                phases[index - 1] = dataclasses.replace(
                    before,
                    segment=PoseSegment.rest_to_rest(before.t0, before.t1 - before.t0, p_start, r_start, p_end, r_end),
                )
            if index + 1 < len(phases):
                following = phases[index + 1]
                p_start, r_start = phases[index].end_pose()
                p_end, r_end = following.end_pose()
                phases[index + 1] = dataclasses.replace(
                    following,
                    segment=PoseSegment.rest_to_rest(
                        following.t0, following.t1 - following.t0, p_start, r_start, p_end, r_end
                    ),
                )
        return EndEffectorPlan(phases)

    def choose_trunk_postures(
        self, planar, ee_plan: EndEffectorPlan, start: PlanStart
    ) -> list[tuple[float, np.ndarray, np.ndarray]]:
        """Trunk (height [m], roll, pitch [rad]) at the end of each phase, so that the arm
        reaches that phase's end pose with the trunk where the walk puts it then.

        Greedy in time: the candidates nearest the previous posture come first (no change
        is best), the first whose arm joint-limit margin is at least PREFERRED_ARM_MARGIN
        wins, else the one with the largest margin. Raises UnreachableGoalError naming the
        phase when no candidate reaches it. The ceiling task's press, for one, is mostly the
        legs raising the trunk: the arm alone cannot push ee_link straight up far.
        """
        cfg = self.config.trunk
        heights = np.linspace(cfg.min_height, cfg.max_height, cfg.posture_candidates)
        pitches = [0.0, -cfg.max_pitch, cfg.max_pitch] if cfg.max_pitch > 0.0 else [0.0]
        candidates = [np.array([h, 0.0, p]) for h in heights for p in pitches]
        current = start.trunk.posture_rates[0].copy()
        q = start.arm_joint_positions
        chosen = []
        for phase in ee_plan.phases:
            position, rotation = phase.end_pose()
            (x, y, yaw), _, _ = planar.evaluate(phase.t1)
            order = sorted(
                [current, *candidates], key=lambda c: float(np.abs((c - current) / [cfg.max_height, 1.0, 1.0]).sum())
            )
            best, best_margin, best_q, miss = None, -math.inf, q, (math.inf, math.inf)
            for posture in order:
                result = self._reach_with_posture(x, y, yaw, posture, position, rotation, q)
                if result is None or not result.converged:
                    if result is not None:
                        miss = min(miss, (result.position_error, result.orientation_error))
                    continue
                if result.limit_margin > best_margin + 1e-6:
                    best, best_margin, best_q = posture, result.limit_margin, result.joint_positions
                if result.limit_margin >= PREFERRED_ARM_MARGIN:
                    break
            if best is None:
                raise UnreachableGoalError(
                    f"the end pose of phase {phase.name!r} is outside the arm's workspace for every trunk height in "
                    f"[{cfg.min_height:.2f}, {cfg.max_height:.2f}] m and pitch within +-{cfg.max_pitch:.2f} rad "
                    f"(best remaining error {miss[0] * 1000:.0f} mm, {math.degrees(miss[1]):.1f} deg)"
                )
            chosen.append((phase.t1, best, best_q))
            current, q = best, best_q
        return chosen

    def _reach_with_posture(self, x, y, yaw, posture, position, rotation, q):
        """Arm IK for a trunk at (x, y, yaw) with `posture`; None when the legs cannot stand there."""
        height, roll, pitch = posture
        trunk_p, trunk_r = np.array([x, y, height]), rotation_from_rpy(roll, pitch, yaw)
        feet = footholds_in_world(self.nominal, np.array([x, y]), yaw, self.config.trunk.ground_height)
        stride = self.config.gait.stride
        try:  # the feet sweep about their nominal footholds while walking (with room to spare)
            lift = self.config.gait.step_height
            for shift in ((0, 0, 0), (stride, 0, 0), (-stride, 0, 0), (0, stride, 0), (0, -stride, 0), (0, 0, lift)):
                self.model.leg_joint_positions(trunk_p, trunk_r, feet + np.array(shift, dtype=float))
        except ModelError:
            return None
        return self.model.solve_arm_ik(trunk_p, trunk_r, position, rotation, q)


def check_walk_distance(start_xy: np.ndarray, goal_xy: np.ndarray, max_distance: float) -> None:
    """Refuse a walk_to goal farther than `max_distance` [m] (its plan would take minutes to
    build and validate; the operator sends waypoints instead)."""
    distance = float(np.linalg.norm(np.asarray(goal_xy, dtype=float) - np.asarray(start_xy, dtype=float)))
    if not distance <= max_distance:
        raise InfeasibleGoalError(
            f"walk goal {distance:.1f} m away: beyond walk.max_distance {max_distance:.1f} m; send nearer waypoints"
        )


def sample_error(sample: PlanSample, position: np.ndarray, rotation: np.ndarray) -> tuple[float, float]:
    """ee_link position [m] and orientation [rad] error of a sample to a pose."""
    from curtainbot_planner.rotations import angle_between

    return float(np.linalg.norm(sample.end_effector.position - position)), angle_between(
        sample.end_effector.rotation, rotation
    )
