"""`run_scenario`: one simulated run of the whole graph, from start to report.

    run_scenario wall_walking --output runs

starts the `sim` graph (the machine process with the scenario's world, the base estimator
in shadow mode, wbc, planner, the bag recorder, the driver's CAN log) with run_graph's
machinery, checks that no node but the recorder reads the simulation's truth (/sim/*),
enables the driver, waits until the machine follows, sends
the scenario's goal, shows the progress, stops the graph cleanly, and writes beside the bag:
summary.json ({"scenario", "metrics": [...], "real_time_factor", "estimation": the
shadow estimator's errors against the truth, "estimation_unaided": the same of the bag replayed
without the total station; an experiment's metrics judge both}), report/ (the bag
analysis: tables and plots) and logs/ (each process's output). Exit status 0 when every
metric meets its bound, 1 when one misses, 2 when the run could not be made.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from curtainbot_bags.analysis import analyze_bag
from curtainbot_bags.bag_reader import read_bag
from curtainbot_bringup.estimation_metrics import START_POSE, contact_summary, estimation_metrics, estimation_summary
from curtainbot_bringup.estimation_replay import unaided_summary
from curtainbot_bringup.exceptions import GraphError
from curtainbot_bringup.fault_injection import Fault, parse_fault
from curtainbot_bringup.graph import Graph, build_graph
from curtainbot_bringup.graph_probe import truth_subscribers
from curtainbot_bringup.operator import Operator, Outcome, Progress
from curtainbot_bringup.runner import GraphRunner
from curtainbot_bringup.scenario_metrics import Metric, fault_scenario_metrics, scenario_metrics
from curtainbot_model.config import default_config_path, load_robot_config
from curtainbot_sim.scenarios import config_file, load_scenarios

SETTLE_TIME = 1.0  # [s] of sim time between the machine following and the goal
AFTER_TIME = 0.5  # [s] of sim time recorded after the result
TRUTH_READERS = ("/bag_recorder",)  # the recorder keeps the truth for the report; nothing else reads it
WALL_TIMEOUT_FACTOR = 30.0  # the run gives up after this many wall seconds per sim second of its limit


@dataclass
class ScenarioRun:
    name: str
    directory: Path
    outcome: Outcome
    metrics: list[Metric]
    real_time_factor: float
    report: dict

    fault: Fault | None = None
    estimation: dict | None = None  # estimation_summary: the shadow estimator against the truth

    @property
    def passed(self) -> bool:
        """Every metric within its bound, and the goal succeeded (a fault run: its metrics only)."""
        return (self.outcome.success or self.fault is not None) and all(m.passed for m in self.metrics)

    def table(self) -> str:
        rows = [f"{'metric':40s} {'value':>12s} {'bound':>10s}  unit  pass"]
        for m in self.metrics:
            value = f"{m.value:.4g}" if math.isfinite(m.value) else "-"
            rows.append(f"{m.name:40s} {value:>12s} {m.bound:>10.4g}  {m.unit:5s} {'yes' if m.passed else 'NO'}")
        rows.append(f"{'real_time_factor':40s} {self.real_time_factor:>12.3f}")
        if self.estimation is not None:
            e = self.estimation
            rows.append(
                f"estimator (shadow): position RMS {1e3 * e['position_error_rms']:.1f} mm, max "
                f"{1e3 * e['position_error_max']:.1f} mm, final {1e3 * e['position_error_final']:.1f} mm; heading "
                f"final {e['heading_error_final_deg']:.2f} deg; tilt max {e['tilt_error_max_deg']:.2f} deg; "
                f"valid {100 * e['valid_fraction']:.0f} %"
            )
        return "\n".join(rows)


class ProgressDisplay:
    """One status line, rewritten in place on a terminal, every few seconds otherwise."""

    def __init__(self, name: str, stream=sys.stdout) -> None:
        self.name, self.stream = name, stream
        self.tty = stream.isatty()
        self.last = 0.0
        self.start = time.monotonic()

    def __call__(self, progress: Progress) -> None:
        now = time.monotonic()
        if now - self.last < (0.5 if self.tty else 5.0):
            return
        self.last = now
        wall = now - self.start
        error = f" ee error {progress.position_error * 1000:5.1f} mm" if math.isfinite(progress.position_error) else ""
        margin = f" margin {progress.margin:4.2f} m" if math.isfinite(progress.margin) else ""
        line = (
            f"[{self.name}] sim {progress.sim_time:6.1f} s  wall {wall:6.0f} s  {progress.phase or '-':9s}"
            f" {100 * progress.fraction:3.0f} %{error}{margin}"
        )
        self.stream.write(("\r" + line + "\x1b[K") if self.tty else line + "\n")
        self.stream.flush()

    def done(self) -> None:
        if self.tty:
            self.stream.write("\n")


def run_scenario(
    name: str, output: str | Path = "runs", *, overrides: tuple[str, ...] = (), show_progress: bool = True
) -> ScenarioRun:
    scenarios = load_scenarios(config_file("scenarios.yaml", "curtainbot_sim"))
    if name not in scenarios:
        raise GraphError(f"unknown scenario '{name}' (scenarios: {', '.join(scenarios)})")
    scenario = scenarios[name]
    fault = parse_fault(scenario.fault, f"scenarios.{name}.fault")  # before anything starts
    directory = Path(output).absolute() / f"{time.strftime('%Y%m%dT%H%M%SZ', time.gmtime())}_{name}"
    directory.mkdir(parents=True)
    graph = build_graph(
        "sim",
        record=directory,
        overrides=(
            f"simulation.scenario={name}",
            *(f"base_estimator.{key}={value}" for key, value in zip(START_POSE, scenario.start, strict=True)),
            f"hydraulics_driver.can_log_file={directory / 'can.blf'}",
            *overrides,
        ),
    )
    killed = fault.killed_process if fault is not None else None
    if killed is not None:
        graph = _not_required(graph, killed)  # its death is the experiment, not the end of the run
    display = ProgressDisplay(name) if show_progress else None
    observe = fault.observe if fault is not None else 0.0
    wall_timeout = WALL_TIMEOUT_FACTOR * (scenario.time_limit + SETTLE_TIME + observe) + 60.0
    wall_start = time.monotonic()
    with GraphRunner(graph, log_dir=directory / "logs", echo=False) as runner:
        operator = Operator(display)
        try:
            operator.enable(runner.check)
            operator.wait_controlling(runner.check)
            # The machine follows from now; the planner hears it from its own driver_status a
            # moment later than the operator does (a goal sent at once was refused so).
            operator.wait_sim_time(operator.progress.sim_time + SETTLE_TIME, runner.check, wall_timeout)
            readers = truth_subscribers(operator.node, TRUTH_READERS)
            if readers:
                raise GraphError(f"nodes subscribed to the simulation's truth: {readers}")
            sim_start, goal_wall = operator.progress.sim_time, time.monotonic()
            outcome = operator.run_goal(
                scenario.goal,
                scenario.time_limit,
                runner.check,
                wall_timeout,
                fault,
                lambda process: os.kill(runner.pids[process], signal.SIGKILL),
            )
            sim_end, end_wall = operator.progress.sim_time, time.monotonic()
            if fault is None:  # a fault run has observed its window already
                operator.wait_sim_time(sim_end + AFTER_TIME, runner.check, wall_timeout)
        finally:
            operator.close()
            if display is not None:
                display.done()
    statuses = runner.stop()
    unclean = {
        process: code
        for process, code in statuses.items()
        if code not in (0, -2) and not (process == killed and code == -signal.SIGKILL)
    }
    if unclean:
        raise GraphError(f"processes did not stop cleanly: {unclean} (logs in {directory / 'logs'})")
    real_time_factor = (sim_end - sim_start) / max(end_wall - goal_wall, 1e-9)
    bags = sorted(p for p in directory.iterdir() if p.is_dir() and p.name.startswith("curtainbot_"))
    if not bags:
        raise GraphError(f"no bag was recorded in {directory}")
    bag = read_bag(bags[-1])
    robot = load_robot_config(default_config_path())
    estimation = estimation_summary(bag)
    contacts = contact_summary(bag)
    unaided = None
    if fault is None:
        metrics = scenario_metrics(bag, scenario, robot, outcome.success, outcome.goal_sent_at)
        unaided = unaided_summary(bag, robot)
        metrics += estimation_metrics(estimation, unaided, scenario.bounds, contacts)
    else:
        metrics = fault_scenario_metrics(bag, scenario, robot, fault, outcome)
    summary = {
        "scenario": name,
        "metrics": [m.as_dict() for m in metrics],
        "real_time_factor": real_time_factor,
        "goal": {"success": outcome.success, "message": outcome.message, "result": outcome.result},
        "fault": None
        if fault is None
        else {**dataclasses.asdict(fault), "injected_at": outcome.fault_at, "response": outcome.fault_response},
        "wall_time": time.monotonic() - wall_start,
        "estimation": estimation,
        "estimation_unaided": unaided,  # the bag replayed without the total station's fixes
        "contact_detection": contacts,  # the estimator's contacts against the simulation's
    }
    (directory / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    report = analyze_bag(bags[-1], directory / "report", bag=bag)
    return ScenarioRun(name, directory, outcome, metrics, real_time_factor, report, fault, estimation)


def _not_required(graph: Graph, process: str) -> Graph:
    graph.process(process)  # GraphError naming the processes when there is no such one
    return dataclasses.replace(
        graph,
        processes=tuple(dataclasses.replace(p, required=False) if p.name == process else p for p in graph.processes),
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="run_scenario", description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario", help="a scenario of config/scenarios.yaml")
    parser.add_argument("--output", default="runs", help="runs directory (a run directory per run inside)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="NODE.PARAM=VALUE")
    args = parser.parse_args(argv)
    try:
        run = run_scenario(args.scenario, args.output, overrides=tuple(args.overrides))
    except GraphError as error:
        print(f"run_scenario: {error}", file=sys.stderr)
        return 2
    print(run.table())
    print(f"goal: {'succeeded' if run.outcome.success else 'FAILED'} {run.outcome.message}")
    print(f"bag, report and summary: {run.directory}")
    return 0 if run.passed else 1


if __name__ == "__main__":
    sys.exit(main())
