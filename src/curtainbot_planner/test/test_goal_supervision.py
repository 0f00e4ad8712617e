"""Goal supervision without DDS: machine health, pause and abort on lost health, the
gripper at pick, the release gate's sequence, and the transfer phase's payload ramp."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from curtainbot_planner.goal_supervision import HealthSupervisor, InstallationSupervisor, PhaseMeasurement
from curtainbot_planner.installation_task import TaskType, build_installation_phases
from curtainbot_planner.machine_health import (
    DRIVER_ENABLED,
    WBC_CONTROLLING,
    DriverReport,
    GripperReport,
    WbcReport,
    machine_problem,
)
from curtainbot_planner.planner_config import INSTALL_PHASES, PlannerConfig

HOLDING = GripperReport(suction_on=True, holding=True, panel_present=True, vacuum=60000.0)
RELEASED = GripperReport()


def driver(state: int = DRIVER_ENABLED, active: bool = True, faults=(), received: float = 10.0) -> DriverReport:
    return DriverReport(state, active, tuple(faults), HOLDING, received)


# Machine health ------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("driver_report", "wbc_report", "problem"),
    [
        (driver(), WbcReport(WBC_CONTROLLING, 10.0), ""),
        (driver(received=9.76), WbcReport(WBC_CONTROLLING, 9.75), ""),  # exactly at the timeout: fresh
        (None, WbcReport(WBC_CONTROLLING, 10.0), "no driver_status"),
        (driver(), None, "no wbc_status"),
        (driver(received=9.7), WbcReport(WBC_CONTROLLING, 10.0), "driver_status stale (0.30 s old)"),
        (driver(), WbcReport(WBC_CONTROLLING, 9.5), "wbc_status stale (0.50 s old)"),
        (driver(state=5, active=False), WbcReport(WBC_CONTROLLING, 10.0), "driver ESTOP, not active"),
        (driver(active=False), WbcReport(WBC_CONTROLLING, 10.0), "driver ENABLED, not active"),
        (driver(faults=[("AXIS_FAULT", "arm")]), WbcReport(WBC_CONTROLLING, 10.0), "driver fault AXIS_FAULT from arm"),
        (driver(), WbcReport(1, 10.0), "WBC HOLDING"),
        (driver(), WbcReport(2, 10.0), "WBC FALLBACK"),
        (driver(state=4, active=False), WbcReport(1, 10.0), "driver FAULT, not active; WBC HOLDING"),
    ],
)
def test_health_names_what_is_wrong(driver_report, wbc_report, problem) -> None:
    assert machine_problem(driver_report, wbc_report, 10.0, 0.25) == problem


def test_the_state_constants_are_the_messages() -> None:
    msg = pytest.importorskip("curtainbot_msgs.msg")
    from curtainbot_planner import machine_health

    assert machine_health.DRIVER_ENABLED == msg.DriverStatus.STATE_ENABLED
    assert machine_health.WBC_CONTROLLING == msg.WbcStatus.MODE_CONTROLLING
    for value, name in machine_health.DRIVER_STATES.items():
        assert getattr(msg.DriverStatus, f"STATE_{name}") == value
    for value, name in machine_health.WBC_MODES.items():
        assert getattr(msg.WbcStatus, f"MODE_{name}") == value


# Pause and abort -----------------------------------------------------------------------
def test_lost_health_pauses_reports_once_and_aborts_after_the_timeout() -> None:
    supervisor = HealthSupervisor(abort_timeout=2.0)
    assert supervisor.update(0.0, "") == supervisor.update(0.01, "")  # running, nothing to report
    first = supervisor.update(1.0, "WBC HOLDING")
    assert first.paused and first.lost == "WBC HOLDING" and not first.abort
    steps = [supervisor.update(1.0 + k * 0.01, "WBC HOLDING") for k in range(1, 199)]
    assert all(s.paused and not s.lost and not s.abort for s in steps)  # one report per episode
    final = supervisor.update(3.0, "driver ESTOP, not active", HOLDING)
    assert final.paused and final.abort.startswith("the machine stopped following for 2.0 s (WBC HOLDING)")
    assert final.abort.endswith("the panel held (60 kPa)")


def test_the_abort_says_what_the_gripper_says_of_the_panel_never_assumes_it() -> None:
    leaking = GripperReport(suction_on=True, holding=False, panel_present=True, vacuum=20000.0)
    for gripper, words in (
        (leaking, "the gripper does NOT hold the panel (20 kPa)"),
        (GripperReport(), "no panel on the cup"),
        (None, "the gripper's state unknown (no fresh driver_status)"),
    ):
        supervisor = HealthSupervisor(abort_timeout=1.0)
        supervisor.update(0.0, "driver FAULT, not active; driver fault VACUUM_LOST from gripper")
        abort = supervisor.update(1.0, "driver FAULT, not active", gripper).abort
        assert abort.endswith(words) and "VACUUM_LOST from gripper" in abort


def test_health_back_within_the_timeout_resumes_and_a_new_episode_starts_afresh() -> None:
    supervisor = HealthSupervisor(abort_timeout=2.0)
    supervisor.update(0.0, "wbc_status stale (0.30 s old)")
    back = supervisor.update(1.9, "")
    assert not back.paused and back.regained
    assert not supervisor.update(1.91, "").regained  # reported once
    again = supervisor.update(2.5, "WBC FALLBACK")
    assert again.lost == "WBC FALLBACK"
    assert not supervisor.update(4.4, "WBC FALLBACK").abort  # 1.9 s into the new episode
    assert supervisor.update(4.5, "WBC FALLBACK").abort


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(0.001, 0.5), st.booleans()), min_size=1, max_size=80))
def test_no_abort_before_the_timeout_of_one_continuous_episode(ticks) -> None:
    """Whatever the sequence of health and ticks: an abort only after abort_timeout of
    uninterrupted loss, and a pause exactly while health is lost."""
    supervisor = HealthSupervisor(abort_timeout=1.0)
    now, lost_since = 0.0, None
    for dt, healthy in ticks:
        now += dt
        step = supervisor.update(now, "" if healthy else "WBC HOLDING")
        lost_since = None if healthy else (now if lost_since is None else lost_since)
        assert step.paused == (not healthy)
        assert bool(step.abort) == (lost_since is not None and now - lost_since >= 1.0)


# Installation: gripper and release gate -----------------------------------------------
@pytest.fixture
def phases():
    config = PlannerConfig().task
    plan = build_installation_phases(
        TaskType.WALL, 0.0, np.array([2.0, 0.0, 1.3]), np.eye(3), np.array([2.5, 0.0, 1.6]), np.eye(3), 100.0, config
    )
    return {p.name: p for p in plan.phases}, plan.phases


def measurement(gripper=HOLDING, errors=(0.0, 0.0), carried=5.0, problem="") -> PhaseMeasurement:
    return PhaseMeasurement(errors, errors, gripper, carried, problem)


def run(supervisor: InstallationSupervisor, t0: float, t1: float, measured: PhaseMeasurement, dt: float = 0.01):
    """Tick the supervisor from t0 to t1 as the node does (the clock held where it says)."""
    t, steps = t0, []
    while t < t1:
        step = supervisor.step(t, measured)
        steps.append((t, step))
        if step.stop:
            break
        t = (step.hold_at if step.hold_at is not None else t) + dt
    return steps


def supervisor_at(name: str, phases) -> InstallationSupervisor:
    _, ordered = phases
    supervisor = InstallationSupervisor(ordered, walking=False, panel_mass=100.0, max_carried_fraction=0.3)
    supervisor.next_phase = [p.name for p in ordered].index(name)
    supervisor.suction_requested = True  # as after pick
    return supervisor


def test_the_plan_has_a_transfer_between_dock_and_release_ramping_the_payload(phases) -> None:
    by_name, ordered = phases
    assert [p.name for p in ordered] == list(INSTALL_PHASES)
    assert INSTALL_PHASES.index("transfer") == INSTALL_PHASES.index("dock") + 1 == INSTALL_PHASES.index("release") - 1
    transfer = by_name["transfer"]
    assert transfer.suction_on and transfer.t1 - transfer.t0 == PlannerConfig().task.phases["transfer"].duration
    payloads = [transfer.payload_at(t) for t in np.linspace(transfer.t0, transfer.t1, 31)]
    assert payloads[0] == 100.0 and payloads[-1] == 0.0 and np.all(np.diff(payloads) <= 0.0)
    np.testing.assert_allclose(transfer.end_pose()[0], by_name["dock"].end_pose()[0])  # held at the mark
    rates = np.gradient(payloads, transfer.t1 / 30.0)
    assert abs(rates[0]) < 5.0 and abs(rates[-1]) < 5.0  # minimum-jerk: it starts and ends at rest
    assert by_name["release"].payload_mass == 0.0 and by_name["release"].suction_on  # until the gate lets go
    assert not by_name["retract"].suction_on


def test_pick_requests_suction_once_and_waits_until_the_gripper_holds(phases) -> None:
    by_name, ordered = phases
    supervisor = InstallationSupervisor(ordered, walking=False, panel_mass=100.0, max_carried_fraction=0.3)
    first = supervisor.step(0.0, measurement(gripper=RELEASED))
    assert first.request_suction is True
    pick = by_name["pick"]
    steps = run(supervisor, 0.01, pick.t1 + 1.0, measurement(gripper=RELEASED))
    assert all(s.request_suction is None for _, s in steps)
    holds = [s.hold_at for _, s in steps if s.hold_at is not None]
    assert holds and all(h == pick.t1 for h in holds)  # waiting at the phase's end, not lifting
    assert supervisor.next_phase == 0
    supervisor.step(pick.t1, measurement(gripper=HOLDING))
    assert supervisor.next_phase == 1  # holding: on to the lift


def test_pick_times_out_with_the_gripper_state_in_the_reason(phases) -> None:
    by_name, ordered = phases
    supervisor = InstallationSupervisor(ordered, walking=False, panel_mass=100.0, max_carried_fraction=0.3)
    supervisor.step(0.0, measurement(gripper=RELEASED))
    steps = run(supervisor, 0.0, 100.0, measurement(gripper=GripperReport(suction_on=True, vacuum=2000.0)))
    stop = steps[-1][1].stop
    assert stop == (
        "phase 'pick' timed out after 6.0 s: the gripper does not hold the panel (vacuum 2000 Pa, panel present: no)"
    )
    assert len(steps) == pytest.approx(by_name["pick"].timeout / 0.01, abs=2)  # timed by the held clock


def test_a_driver_refusing_suction_stops_the_goal_with_its_reason(phases) -> None:
    _, ordered = phases
    supervisor = InstallationSupervisor(ordered, walking=False, panel_mass=100.0, max_carried_fraction=0.3)
    supervisor.step(0.0, measurement(gripper=RELEASED))
    supervisor.suction_answer(False, "driver DISABLED")
    stop = supervisor.step(0.01, measurement(gripper=RELEASED)).stop
    assert stop == "suction on refused by the driver: driver DISABLED"


def test_the_release_waits_for_the_gate_then_for_the_gripper_then_retracts(phases) -> None:
    by_name, _ = phases
    supervisor = supervisor_at("release", phases)
    release = by_name["release"]
    waiting = supervisor.step(release.t0, measurement(carried=92.0))
    assert waiting.hold_at == release.t0 and waiting.request_suction is None
    assert waiting.refusal == "the arm still carries 92 kg of 100 kg: the mount has not taken the panel"
    granted = supervisor.step(release.t0 + 0.01, measurement(carried=10.0))
    assert granted.request_suction is False and granted.hold_at == release.t0
    still_on = supervisor.step(release.t0 + 0.01, measurement(carried=10.0))
    assert still_on.request_suction is None and still_on.hold_at == release.t0  # waits for the gripper
    off = supervisor.step(release.t0 + 0.01, measurement(gripper=RELEASED, carried=0.0))
    assert off.hold_at is None and supervisor.released
    run(supervisor, release.t0 + 0.02, release.t1 + 0.01, measurement(gripper=RELEASED, carried=0.0))
    assert supervisor.phase.name == "retract"
    assert supervisor.phase_errors["release"] == (0.0, 0.0)


@pytest.mark.parametrize(
    ("measured", "reason"),
    [
        (measurement(carried=92.0), "release refused: the arm still carries 92 kg of 100 kg"),
        (measurement(errors=(0.004, 0.0)), "release refused: ee_link 4.0 mm, 0.00 deg from the mark"),
        (measurement(problem="WBC HOLDING"), "release refused: the machine is not following: WBC HOLDING"),
        (measurement(carried=None), "release refused: no arm joint efforts"),
    ],
)
def test_a_refused_release_ends_the_goal_at_the_timeout_with_the_panel_held(phases, measured, reason) -> None:
    by_name, _ = phases
    supervisor = supervisor_at("release", phases)
    steps = run(supervisor, by_name["release"].t0, 1000.0, measured)
    assert steps[-1][1].stop.startswith(reason)
    assert all(s.request_suction is None for _, s in steps)  # never asked to let go
    assert all(s.hold_at == by_name["release"].t0 for _, s in steps[:-1])  # held at the release point
    assert supervisor.suction_requested is True


def test_a_driver_refusing_the_release_ends_the_goal_with_its_reason(phases) -> None:
    by_name, _ = phases
    supervisor = supervisor_at("release", phases)
    assert supervisor.step(by_name["release"].t0, measurement()).request_suction is False
    supervisor.suction_answer(False, "release refused: driver STOPPING")
    stop = supervisor.step(by_name["release"].t0 + 0.01, measurement()).stop
    assert stop == "release refused by the driver: release refused: driver STOPPING"


def test_walking_the_release_must_be_granted_within_the_phase(phases) -> None:
    by_name, ordered = phases
    supervisor = InstallationSupervisor(ordered, walking=True, panel_mass=100.0, max_carried_fraction=0.3)
    supervisor.next_phase, supervisor.suction_requested = [p.name for p in ordered].index("release"), True
    release = by_name["release"]
    assert supervisor.step(release.t0, measurement(carried=92.0)).hold_at is None  # the trunk cannot wait
    assert supervisor.step(release.t1, measurement(carried=92.0)).stop.startswith("release refused")


def test_each_phase_waits_for_its_tolerance_and_times_out_with_the_error(phases) -> None:
    by_name, _ = phases
    supervisor = supervisor_at("dock", phases)
    dock = by_name["dock"]
    steps = run(supervisor, dock.t1 - 0.05, 1000.0, measurement(errors=(0.0042, math.radians(0.2))))
    assert steps[-1][1].stop == "phase 'dock' timed out after 12.0 s: ee_link 4.2 mm, 0.20 deg from its target"
    assert {s.hold_at for _, s in steps[6:-1]} == {dock.t1}
