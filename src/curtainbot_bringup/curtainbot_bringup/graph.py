"""The graphs as plain data: which processes, with which parameter files and parameters.

One description per graph, read by both the launch files (`ros2 launch` on the robot's PC)
and the launch-free runner (`run_graph` here), so the two cannot start different graphs.
Nothing here touches the file system: installed files are named by package and path
(`ShareFile`, found as share/<package>/<path> through the ament index when the command
lines are built, see `commands.py`).

| graph | processes (package/executable) | clock |
|---|---|---|
| `sim` | machine (simulation + hydraulics_driver), base_estimator (shadow), wbc, planner, [bag_recorder] | sim time |
| `robot` | hydraulics_driver (socketcan, can0..can2), base_estimator, wbc, planner, [bag_recorder] | wall clock |
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from curtainbot_bringup.exceptions import GraphError


@dataclass(frozen=True)
class ShareFile:
    """A file installed in share/<package>/<path> (config/... as each package's setup.py installs it)."""

    package: str
    path: str

    def __str__(self) -> str:
        return f"share/{self.package}/{self.path}"


# A ROS parameter value as the description gives it (a ShareFile becomes its installed path).
Value = bool | int | float | str | ShareFile | list


@dataclass(frozen=True)
class GraphProcess:
    """One operating-system process of a graph: an executable hosting one or more nodes.

    A process with one node is started with `-r __node:=<node>` (its name is the graph's,
    not only the code's); a process with several keeps the names in its code (a remap
    would rename them all). After the parameter files (so they win) come `parameters`
    (every node of the process), `node_parameters` (one node each) and `overrides` (one node
    each: --set, checked against everything before). `declared` names, per node and with
    their types, the parameters a node declares that nothing before gives a value, so that
    --set can override them (and nothing else: a misspelt name is refused).
    """

    name: str
    package: str
    executable: str
    nodes: tuple[str, ...]
    parameter_files: tuple[ShareFile, ...] = ()
    parameters: Mapping[str, Value] = field(default_factory=dict)
    node_parameters: Mapping[str, Mapping[str, Value]] = field(default_factory=dict)
    overrides: Mapping[str, Mapping[str, Value]] = field(default_factory=dict)
    declared: Mapping[str, Mapping[str, type]] = field(default_factory=dict)
    required: bool = True  # the graph fails (and stops) when this process exits


@dataclass(frozen=True)
class Graph:
    name: str
    processes: tuple[GraphProcess, ...]

    def process(self, name: str) -> GraphProcess:
        for process in self.processes:
            if process.name == name:
                return process
        raise GraphError(f"graph '{self.name}' has no process '{name}' (processes: {self.process_names})")

    @property
    def process_names(self) -> list[str]:
        return [p.name for p in self.processes]

    def process_of_node(self, node: str) -> GraphProcess:
        for process in self.processes:
            if node in process.nodes:
                return process
        nodes = [n for p in self.processes for n in p.nodes]
        raise GraphError(f"graph '{self.name}' has no node '{node}' (nodes: {nodes})")


ROBOT_CONFIG = ShareFile("curtainbot_model", "config/robot.yaml")
WBC_CONFIG = ShareFile("curtainbot_wbc", "config/wbc.yaml")
PLANNER_PARAMETERS = ShareFile("curtainbot_planner", "config/planner.yaml")
HYDRAULICS_PARAMETERS = ShareFile("curtainbot_hydraulics", "config/hydraulics.yaml")
SIM_CONFIG = ShareFile("curtainbot_sim", "config/sim.yaml")
SCENARIOS = ShareFile("curtainbot_sim", "config/scenarios.yaml")
RECORDING_PARAMETERS = ShareFile("curtainbot_bags", "config/recording.yaml")
ESTIMATION_CONFIG = ShareFile("curtainbot_estimation", "config/estimation.yaml")

SIM_NODE = "simulation"  # the MuJoCo node of curtainbot_sim's `machine` process (next to hydraulics_driver)
RECORD_DIR_PARAMETER = "output_dir"  # the bag recorder's parameter for the bag's directory
ROBOT_CAN_CHANNELS = ["can0", "can1", "can2"]  # socketcan channels of legs_left, legs_right, arm


def _clock(sim_time: bool) -> dict[str, Value]:
    return {"use_sim_time": True} if sim_time else {}


def wbc_process(sim_time: bool) -> GraphProcess:
    """The whole-body controller. config/wbc.yaml is the controller's own file (levels, gains,
    contact model), not a ROS parameter file: the node loads it by path (`wbc_config`); its
    `rate` and `stale_timeout` are the defaults of the node's parameters of those names."""
    return GraphProcess(
        name="wbc",
        package="curtainbot_wbc",
        executable="wbc",
        nodes=("wbc",),
        parameters={**_clock(sim_time), "robot_config": ROBOT_CONFIG, "wbc_config": WBC_CONFIG},
        declared={"wbc": {"rate": float, "stale_timeout": float}},
    )


ESTIMATE_TOPIC_IN_SIMULATION = "estimation/base_state"  # shadow mode: the WBC controls on the simulation's


def estimator_process(sim_time: bool, base_state_topic: str = "base_state") -> GraphProcess:
    """The base estimator (IMU, joint states, contact schedule -> base_state). Its start pose
    (odom's origin and heading) is the operator's: `--set base_estimator.start_x=...`."""
    return GraphProcess(
        name="base_estimator",
        package="curtainbot_estimation",
        executable="base_estimator",
        nodes=("base_estimator",),
        parameters={
            **_clock(sim_time),
            "robot_config": ROBOT_CONFIG,
            "estimation_config": ESTIMATION_CONFIG,
            "base_state_topic": base_state_topic,
        },
        declared={"base_estimator": {"start_x": float, "start_y": float, "start_yaw": float}},
    )


def planner_process(sim_time: bool) -> GraphProcess:
    return GraphProcess(
        name="planner",
        package="curtainbot_planner",
        executable="planner",
        nodes=("planner",),
        parameter_files=(PLANNER_PARAMETERS,),
        parameters=_clock(sim_time),
    )


def hydraulics_driver_process() -> GraphProcess:
    """The driver on the robot's three CAN buses (config/hydraulics.yaml is the virtual bus's)."""
    return GraphProcess(
        name="hydraulics_driver",
        package="curtainbot_hydraulics",
        executable="hydraulics_driver",
        nodes=("hydraulics_driver",),
        parameter_files=(HYDRAULICS_PARAMETERS,),
        parameters={"interface": "socketcan", "channels": list(ROBOT_CAN_CHANNELS)},
    )


def machine_process() -> GraphProcess:
    """The simulated machine: MuJoCo and the hydraulics driver in one process (python-can's
    virtual bus joins the buses of one process only), the driver with its parameter file.
    config/sim.yaml and scenarios.yaml are the simulation's own files, read by path. The
    simulation publishes /clock from wall-clock timers, so use_sim_time is right for both."""
    return GraphProcess(
        name="machine",
        package="curtainbot_sim",
        executable="machine",
        nodes=(SIM_NODE, "hydraulics_driver"),
        parameter_files=(HYDRAULICS_PARAMETERS,),
        parameters=_clock(True),
        node_parameters={SIM_NODE: {"sim_config": SIM_CONFIG, "scenarios": SCENARIOS, "robot_config": ROBOT_CONFIG}},
        declared={
            SIM_NODE: {"scenario": str, "real_time_factor": float, "max_command_lag": float, "max_target_lag": float}
        },
    )


def bag_recorder_process(output_dir: str | Path, sim_time: bool) -> GraphProcess:
    """The recorder: required, since a run whose recording died has lost its evidence."""
    return GraphProcess(
        name="bag_recorder",
        package="curtainbot_bags",
        executable="bag_recorder",
        nodes=("bag_recorder",),
        parameter_files=(RECORDING_PARAMETERS,),
        parameters={**_clock(sim_time), RECORD_DIR_PARAMETER: str(Path(output_dir).absolute())},
    )


def sim_graph(record: str | Path | None = None) -> Graph:
    estimator = estimator_process(True, ESTIMATE_TOPIC_IN_SIMULATION)
    processes = [machine_process(), estimator, wbc_process(True), planner_process(True)]
    if record:
        processes.append(bag_recorder_process(record, True))
    return Graph("sim", tuple(processes))


def robot_graph(record: str | Path | None = None) -> Graph:
    processes = [hydraulics_driver_process(), estimator_process(False), wbc_process(False), planner_process(False)]
    if record:
        processes.append(bag_recorder_process(record, False))
    return Graph("robot", tuple(processes))


GRAPHS: dict[str, Callable[..., Graph]] = {"sim": sim_graph, "robot": robot_graph}


def parse_override(text: str) -> tuple[str, str, Value]:
    """`node.param=value` (value in YAML: 50.0, true, virtual, [can0, can1]) -> (node, param, value).

    The node is the part before the first dot (node names have none); the rest is the
    parameter's name, dots included (`planner.gait.pattern=ripple`)."""
    target, sep, raw = text.partition("=")
    node, dot, name = target.strip().partition(".")
    if not sep or not dot or not node or not name or not raw.strip():
        raise GraphError(f"override '{text}': expected NODE.PARAM=VALUE, e.g. planner.rate=50.0")
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError as error:
        raise GraphError(f"override '{text}': the value is not YAML ({error})") from error
    if not isinstance(value, bool | int | float | str | list):
        raise GraphError(f"override '{text}': a parameter value is a bool, number, string or list")
    return node, name, value


def apply_overrides(graph: Graph, overrides: Iterable[str | tuple[str, str, Value]]) -> Graph:
    """The graph with each override added to its node's `overrides` (the last one of a name
    wins); an unknown node raises GraphError naming the graph's nodes. Names and types
    are checked against the parameter files when the command lines are built."""
    per_process: dict[str, dict[str, dict[str, Value]]] = {}
    for override in overrides:
        node, name, value = parse_override(override) if isinstance(override, str) else override
        process = graph.process_of_node(node)
        nodes = per_process.setdefault(process.name, {n: dict(v) for n, v in process.overrides.items()})
        nodes.setdefault(node, {})[name] = value
    return dataclasses.replace(
        graph,
        processes=tuple(
            dataclasses.replace(p, overrides=per_process[p.name]) if p.name in per_process else p
            for p in graph.processes
        ),
    )


def build_graph(
    name: str, *, record: str | Path | None = None, overrides: Iterable[str | tuple[str, str, Value]] = ()
) -> Graph:
    """The graph `name` (`sim` or `robot`), with a bag recorder writing to `record` when
    given, and the --set overrides (`node.param=value`) applied."""
    if name not in GRAPHS:
        raise GraphError(f"unknown graph '{name}' (graphs: {sorted(GRAPHS)})")
    return apply_overrides(GRAPHS[name](record), overrides)
