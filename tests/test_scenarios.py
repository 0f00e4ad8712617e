"""The paper's experiments, each a run of the whole graph in simulation (run_scenario):
the machine process (MuJoCo behind the mock CAN bus and the hydraulics driver), the WBC and
the planner in their own processes over DDS on localhost, the bag recorder, the operator
sending the goal. Each prints its metrics table and fails when a metric misses its bound
(config/scenarios.yaml); the run directory keeps the bag, the CAN log, the report and
summary.json."""

from __future__ import annotations

import json

import pytest

from curtainbot_bringup.scenario_runner import run_scenario

pytestmark = pytest.mark.ros

EXPERIMENTS = ["turn_360", "wall_walking", "pose_adjust_walking", "ceiling", "floor"]
# Issue 13's faults: judged on the window after the fault (the panel held, the machine still,
# the goal ended with its reason, nothing moving again), not on the goal's success.
FAULTS = [
    "fault_wbc_killed_dock",
    "fault_planner_killed_dock",
    "fault_estop_dock",
    "fault_vacuum_lift",
    "fault_wbc_killed_tripod",
]


def _run(name: str, tmp_path):
    run = run_scenario(name, tmp_path, show_progress=False)
    print(f"\n{name}\n{run.table()}")
    summary = json.loads((run.directory / "summary.json").read_text())
    assert summary["scenario"] == name and summary["real_time_factor"] > 0.0
    assert {m["name"] for m in summary["metrics"]} == {m.name for m in run.metrics}
    assert (run.directory / "report" / "report.md").is_file() and (run.directory / "can.blf").stat().st_size > 0
    failed = [m for m in run.metrics if not m.passed]
    assert not failed, f"{name}: {[(m.name, m.value, m.bound) for m in failed]} ({run.directory})"
    return run


@pytest.mark.timeout(300)
def test_the_graph_stands_records_and_reports(tmp_path) -> None:
    """The whole graph for 6 s of sim time: every process up, the driver enabled, the bag,
    the CAN log, the report and summary.json written, every common metric within bounds."""
    run = _run("stand", tmp_path)
    assert {"min_stability_margin", "max_cylinder_force_ratio", "min_base_height"} <= {m.name for m in run.metrics}


@pytest.mark.scenario  # minutes each: `make scenarios` (deselected from `make test`)
@pytest.mark.timeout(1500)
@pytest.mark.parametrize("name", EXPERIMENTS)
def test_experiment(name: str, tmp_path) -> None:
    _run(name, tmp_path)


@pytest.mark.scenario
@pytest.mark.timeout(1500)
@pytest.mark.parametrize("name", FAULTS)
def test_fault(name: str, tmp_path) -> None:
    run = _run(name, tmp_path)
    fault = json.loads((run.directory / "summary.json").read_text())["fault"]
    assert fault["injected_at"] is not None and fault["injected_at"] > 0.0, fault
