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
