"""Supervision of a running goal: the plan clock runs only while the machine follows.

`HealthSupervisor` (every goal): when the machine's health is lost the plan is paused
(the node stops its plan clock and publishes the frozen targets at rest), the reason is
reported once, and after `abort_timeout` the goal aborts with it and the gripper's word on
the panel (never assumed: a vacuum leak can have let it go). Health
back within the timeout: the plan continues where it stopped.

`InstallationSupervisor` (install goals): each phase must end within its tolerance, as
measured, before its timeout; the plan clock waits at a phase's end (standing: every target
is at rest there) until it does. On top of that the gripper: at `pick` suction on is
requested and the plan waits at the phase's end until the gripper holds the panel; at
`release` the plan waits at the phase's start until the release gate grants the release,
requests suction off and waits until the gripper reports it off. Phase time counts only
while the machine is healthy (the node does not step this supervisor while paused).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from curtainbot_planner.end_effector_plan import Phase
from curtainbot_planner.machine_health import GripperReport, gripper_words
from curtainbot_planner.release_gate import ReleaseEvidence, release_refusal


@dataclass(frozen=True)
class HealthStep:
    paused: bool  # hold the plan clock and the targets
    lost: str = ""  # health was just lost: report this once (WARN)
    regained: bool = False  # health just came back (INFO)
    abort: str = ""  # end the goal with this reason


class HealthSupervisor:
    """One episode of lost health at a time: pause, report once, abort after the timeout."""

    def __init__(self, abort_timeout: float) -> None:
        self.abort_timeout = abort_timeout
        self.lost_since: float | None = None
        self.reason = ""

    def update(self, now: float, problem: str, gripper: GripperReport | None = None) -> HealthStep:
        if not problem:
            if self.lost_since is None:
                return HealthStep(paused=False)
            self.lost_since, self.reason = None, ""
            return HealthStep(paused=False, regained=True)
        if self.lost_since is None:
            self.lost_since, self.reason = now, problem
            return HealthStep(paused=True, lost=problem)
        if now - self.lost_since >= self.abort_timeout:
            return HealthStep(
                paused=True,
                abort=f"the machine stopped following for {self.abort_timeout:.1f} s ({self.reason}): "
                f"goal aborted, the plan held where it stopped, {gripper_words(gripper)}",
            )
        return HealthStep(paused=True)


@dataclass(frozen=True)
class PhaseMeasurement:
    """What the node measured for this tick (plain numbers, inf when unknown)."""

    errors_to_phase_end: tuple[float, float]  # [m, rad] measured ee_link to the current phase's end pose
    errors_to_target: tuple[float, float]  # [m, rad] measured ee_link to the running target (walking)
    gripper: GripperReport | None
    carried_mass: float | None  # [kg] from the arm's efforts
    machine_problem: str


@dataclass(frozen=True)
class PhaseStep:
    hold_at: float | None = None  # hold the plan clock at this plan time
    stop: str = ""  # stop the goal smoothly with this reason (the panel held)
    request_suction: bool | None = None  # call the driver's `suction` service with this
    refusal: str = ""  # the release gate's current refusal (for feedback / diagnostics)


@dataclass
class InstallationSupervisor:
    phases: list[Phase]
    walking: bool
    panel_mass: float  # [kg]
    max_carried_fraction: float
    next_phase: int = 0  # the first phase not yet confirmed
    held: float = 0.0  # [s] plan-clock hold within the current phase (counts towards its timeout)
    suction_requested: bool | None = None  # the latest request sent
    driver_refusal: str = ""  # the driver refused the latest request (its message)
    released: bool = False  # the gripper confirmed suction off
    refusal: str = ""
    phase_errors: dict[str, tuple[float, float]] = field(default_factory=dict)

    @property
    def phase(self) -> Phase | None:
        return self.phases[self.next_phase] if self.next_phase < len(self.phases) else None

    def suction_answer(self, granted: bool, message: str) -> None:
        """The driver's answer to the latest `suction` request."""
        if not granted:
            self.driver_refusal = message or "no reason given"

    def step(self, t: float, measured: PhaseMeasurement) -> PhaseStep:
        phase = self.phase
        if phase is None:
            return PhaseStep()
        elapsed = t - phase.t0 + self.held
        if self.driver_refusal:
            verb = "suction on" if self.suction_requested else "release"
            return PhaseStep(stop=f"{verb} refused by the driver: {self.driver_refusal}")
        if phase.name == "pick" and self.suction_requested is None:
            self.suction_requested = True
            return PhaseStep(request_suction=True)
        if phase.name == "release" and not self.released:
            return self._release(phase, t, elapsed, measured)
        if t < phase.t1:
            return PhaseStep()
        errors = measured.errors_to_target if self.walking else measured.errors_to_phase_end
        within = errors[0] <= phase.position_tolerance and errors[1] <= phase.orientation_tolerance
        gripper = measured.gripper
        holding = gripper is not None and gripper.holding
        if within and (phase.name != "pick" or holding):
            self.phase_errors[phase.name] = errors
            self.next_phase, self.held = self.next_phase + 1, 0.0
            return PhaseStep()
        if elapsed >= phase.timeout:
            if phase.name == "pick" and within:
                detail = (
                    "no gripper feedback"
                    if gripper is None
                    else f"the gripper does not hold the panel (vacuum {gripper.vacuum:.0f} Pa, "
                    f"panel present: {'yes' if gripper.panel_present else 'no'})"
                )
            elif errors[0] == math.inf:
                detail = "no ee_link measurement"
            else:
                detail = f"ee_link {errors[0] * 1000:.1f} mm, {math.degrees(errors[1]):.2f} deg from its target"
            return PhaseStep(stop=f"phase {phase.name!r} timed out after {phase.timeout:.1f} s: {detail}")
        if self.walking:
            return PhaseStep()  # the trunk cannot wait: the tracking error decides
        return self._hold(t, phase.t1)

    def _hold(self, t: float, at: float, refusal: str = "") -> PhaseStep:
        self.held += max(t - at, 0.0)
        return PhaseStep(hold_at=at, refusal=refusal)

    def _release(self, phase: Phase, t: float, elapsed: float, measured: PhaseMeasurement) -> PhaseStep:
        """Wait at the release's start for the gate, request suction off, wait for the gripper."""
        if t < phase.t0:
            return PhaseStep()
        if self.suction_requested is False:  # requested: wait for the gripper to let go
            gripper = measured.gripper
            if gripper is not None and not gripper.suction_on:
                self.released = True
                return PhaseStep()
            if elapsed >= phase.timeout or (self.walking and t >= phase.t1):
                return PhaseStep(stop=f"release: the gripper still reports suction on {elapsed:.1f} s into the release")
            return PhaseStep() if self.walking else self._hold(t, phase.t0)
        evidence = ReleaseEvidence(
            measured.machine_problem,
            measured.errors_to_target[0] if self.walking else measured.errors_to_phase_end[0],
            measured.errors_to_target[1] if self.walking else measured.errors_to_phase_end[1],
            measured.carried_mass,
            self.panel_mass,
        )
        refusal = release_refusal(
            evidence, phase.position_tolerance, phase.orientation_tolerance, self.max_carried_fraction
        )
        self.refusal = refusal
        if not refusal:
            self.suction_requested = False
            hold = PhaseStep() if self.walking else self._hold(t, phase.t0)
            return PhaseStep(hold_at=hold.hold_at, request_suction=False)
        # walking, the clock cannot wait: the release must be granted before the phase ends
        if elapsed >= phase.timeout or (self.walking and t >= phase.t1):
            return PhaseStep(stop=f"release refused: {refusal}", refusal=refusal)
        return PhaseStep(refusal=refusal) if self.walking else self._hold(t, phase.t0, refusal)
