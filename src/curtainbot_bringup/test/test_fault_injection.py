"""The `fault:` section of a scenario (no ROS): what parses, what is refused with the key
named, and the fault scenarios of config/scenarios.yaml."""

from __future__ import annotations

import pytest

from curtainbot_bringup.exceptions import ScenarioError
from curtainbot_bringup.fault_injection import ACTIONS, PHASES, Fault, parse_fault
from curtainbot_bringup.fault_metrics import KIND_VACUUM_LOST
from curtainbot_sim.scenarios import config_file, load_scenarios

FAULT_SCENARIOS = {
    "fault_wbc_killed_dock": ("dock", "kill_wbc"),
    "fault_planner_killed_dock": ("dock", "kill_planner"),
    "fault_estop_dock": ("dock", "estop"),
    "fault_vacuum_lift": ("lift", "vacuum_leak"),
    "fault_wbc_killed_tripod": ("align", "kill_wbc"),
}


def test_a_fault_section_parses_with_its_default_window() -> None:
    assert parse_fault(None, "s") is None
    fault = parse_fault({"phase": "dock", "after": 0.5, "action": "kill_wbc"}, "s")
    assert fault == Fault("dock", 0.5, "kill_wbc", 10.0)
    assert fault.killed_process == "wbc"
    assert parse_fault({"phase": "lift", "after": 0, "action": "estop", "observe": 2}, "s").killed_process is None
    assert Fault("dock", 0.0, "kill_planner").killed_process == "planner"


@pytest.mark.parametrize(
    ("raw", "message"),
    [
        ("dock", r"^scenarios\.x\.fault: expected a mapping with phase, after, action, observe"),
        ({"phase": "dock", "after": 1, "action": "estop", "when": 2}, r"unknown key\(s\) \['when'\]"),
        (
            {"phase": "docking", "after": 1, "action": "estop"},
            r"scenarios\.x\.fault\.phase: 'docking' is not one of pick",
        ),
        ({"phase": "dock", "after": 1, "action": "kill_driver"}, r"\.action: 'kill_driver' is not one of kill_wbc"),
        ({"phase": "dock", "action": "estop"}, r"\.after: missing"),
        ({"phase": "dock", "after": -0.1, "action": "estop"}, r"\.after: -0\.1 must be at least 0"),
        ({"phase": "dock", "after": "soon", "action": "estop"}, r"\.after: 'soon' is not a finite number"),
        ({"phase": "dock", "after": True, "action": "estop"}, r"\.after: True is not a finite number"),
        ({"phase": "dock", "after": 1, "action": "estop", "observe": 0}, r"\.observe: 0 must be positive"),
        ({"phase": "dock", "after": 1, "action": "estop", "observe": float("inf")}, r"\.observe: inf is not a finite"),
    ],
    ids=[
        "not-a-mapping",
        "unknown-key",
        "phase",
        "action",
        "after-missing",
        "after-negative",
        "after-text",
        "after-bool",
        "observe-zero",
        "observe-inf",
    ],
)
def test_bad_fault_sections_are_refused_naming_the_key(raw, message) -> None:
    with pytest.raises(ScenarioError, match=message):
        parse_fault(raw, "scenarios.x.fault")


def test_the_fault_scenarios_of_the_config() -> None:
    scenarios = load_scenarios(config_file("scenarios.yaml", "curtainbot_sim"))
    faults = {name: parse_fault(s.fault, name) for name, s in scenarios.items()}
    assert {name for name, fault in faults.items() if fault is not None} == set(FAULT_SCENARIOS)
    for name, (phase, action) in FAULT_SCENARIOS.items():
        fault, scenario = faults[name], scenarios[name]
        assert (fault.phase, fault.action, fault.observe) == (phase, action, 10.0), name
        assert scenario.goal.action == "install_panel" and scenario.goal.panel_mass == 100.0, name
        assert scenario.bounds["max_base_motion_after_fault"] <= 0.010, name
        assert scenario.bounds["max_stance_foot_slide_after_fault"] <= 0.005, name
    assert faults["fault_wbc_killed_tripod"].after > 0.0  # mid-stride, not at the phase's first sample
    assert set(ACTIONS) == {f.action for f in faults.values() if f is not None}
    assert all(f.phase in PHASES for f in faults.values() if f is not None)


def test_the_vacuum_fault_kind_is_the_message_constant() -> None:
    from curtainbot_msgs.msg import Fault as FaultMessage

    assert FaultMessage.KIND_VACUUM_LOST == KIND_VACUUM_LOST
