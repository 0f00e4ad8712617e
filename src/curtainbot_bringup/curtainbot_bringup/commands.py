"""From a graph's description to command lines, the same for run_graph and for launch.

Executables and installed files are found through the ament index (AMENT_PREFIX_PATH), as
launch_ros finds them; each parameter file must address a node of its process (so a file
that is not a ROS parameter file, such as config/wbc.yaml, is refused); each override must
name a parameter that a file, the description or `declared` gives, and is converted to its
type (50 -> 50.0 for a double: rclpy refuses an integer for a double parameter). Values are
written in the YAML that rcl parses after `-p name:=`, strings single-quoted.

Every `-p` names its node (`-p wbc:rate:=100.0`), never the wildcard: rcl keeps a
wildcard rule and a node's rules (its parameter file's included) in separate entries, and
rclpy lets the entry created last win, so `-p interface:=socketcan` after a file keyed
`hydraulics_driver` would beat a later `-p hydraulics_driver:interface:=virtual`. Within one
node's entry the later rule wins: files first, then the description's parameters, then the
overrides.
"""

from __future__ import annotations

import contextlib
import difflib
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import yaml

from curtainbot_bringup.exceptions import GraphError
from curtainbot_bringup.graph import Graph, GraphProcess, ShareFile, Value

# Added to every process's environment (by run_graph and by the launch files): Python nodes
# write each line when it is printed, not when a pipe's buffer fills, and a node that
# crashes (SIGSEGV, SIGABRT ...) writes every thread's Python stack into its log first.
PROCESS_ENVIRONMENT = {"PYTHONUNBUFFERED": "1", "PYTHONFAULTHANDLER": "1"}
SIGINT_TIMEOUT = 5.0  # [s] after SIGINT, SIGTERM (launch's sigterm_timeout default)
SIGTERM_TIMEOUT = 5.0  # [s] after SIGTERM, SIGKILL (launch's sigkill_timeout default)


@dataclass(frozen=True)
class ProcessCommand:
    """A process ready to start: `argv` is what run_graph executes; launch_ros builds the same
    line from package, executable and ros_arguments."""

    name: str
    package: str
    executable: str
    executable_path: Path
    ros_arguments: tuple[str, ...]
    nodes: tuple[str, ...]
    required: bool

    @property
    def argv(self) -> list[str]:
        return [str(self.executable_path), "--ros-args", *self.ros_arguments]


def _package_prefix(package: str) -> Path | None:
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix

    try:
        return Path(get_package_prefix(package))
    except PackageNotFoundError:
        return None


def find_executable(package: str, executable: str) -> Path:
    """<prefix>/lib/<package>/<executable>, where `ros2 run` and launch_ros look."""
    prefix = _package_prefix(package)
    if prefix is None:
        raise GraphError(
            f"executable '{executable}' of package '{package}' not found: the package is not installed "
            "(not in the ament index of AMENT_PREFIX_PATH)"
        )
    path = prefix / "lib" / package / executable
    if not (path.is_file() and os.access(path, os.X_OK)):
        raise GraphError(f"executable '{executable}' of package '{package}' not found: no executable {path}")
    return path


def find_share_file(file: ShareFile) -> Path:
    prefix = _package_prefix(file.package)
    if prefix is None:
        raise GraphError(f"{file} not found: package '{file.package}' is not installed")
    path = prefix / "share" / file.package / file.path
    if not path.is_file():
        raise GraphError(f"{file} not found: no file {path} (is it in the package's setup.py data_files?)")
    return path


def format_value(value: Value) -> str:
    """A parameter value as rcl's `-p name:=<YAML>` reads it back with its type."""
    if isinstance(value, ShareFile):
        value = str(find_share_file(value))
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else {math.inf: ".inf", -math.inf: "-.inf"}.get(value, ".nan")
    if isinstance(value, str):
        return "'" + value.replace("'", "''") + "'"  # quoted: 'true' or '1.0' stays a string
    if isinstance(value, list | tuple):
        if not value:
            raise GraphError("an empty list has no parameter type; give at least one element")
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    raise GraphError(f"{value!r} ({type(value).__name__}) is not a parameter value")


def _flatten(parameters: Mapping, prefix: str = "") -> dict[str, object]:
    flat: dict[str, object] = {}
    for key, value in parameters.items():
        if isinstance(value, Mapping):
            flat.update(_flatten(value, f"{prefix}{key}."))
        else:
            flat[f"{prefix}{key}"] = value
    return flat


def parameters_in_file(path: Path, nodes: tuple[str, ...]) -> dict[str, dict[str, object]]:
    """Each node's parameters (dotted names) that the ROS parameter file at `path` sets, for
    the nodes it addresses (`node`, `/node`, `/**`); GraphError when it addresses none."""
    try:
        content = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as error:
        raise GraphError(f"{path}: not readable as YAML ({error})") from error
    found: dict[str, dict[str, object]] = {}
    if isinstance(content, Mapping):
        for key, entry in content.items():
            targets = nodes if str(key) in ("/**", "**") else [n for n in nodes if str(key).lstrip("/") == n]
            if targets and isinstance(entry, Mapping) and isinstance(entry.get("ros__parameters"), Mapping):
                for node in targets:
                    found.setdefault(node, {}).update(_flatten(entry["ros__parameters"]))
    if not found:
        keys = list(content) if isinstance(content, Mapping) else []
        raise GraphError(
            f"{path} is not a ROS parameter file of node(s) {list(nodes)}: no '<node>: ros__parameters:' "
            f"entry for them (top-level keys: {keys[:8]})"
        )
    return found


def _reference_type(value: object) -> type:
    if isinstance(value, ShareFile):
        return str
    return list if isinstance(value, list | tuple) else type(value)


def coerce_value(value: Value, expected: type, where: str) -> Value:
    """`value` as a parameter of type `expected` (an int for a double, an integral float for an
    integer, a number that YAML read as a string: 1e-6); GraphError when it is not one."""
    number = value
    if isinstance(value, str) and expected in (int, float):
        with contextlib.suppress(ValueError):
            number = float(value)
    if expected is float and isinstance(number, int | float) and not isinstance(number, bool):
        return float(number)
    integral = isinstance(number, int) or (isinstance(number, float) and number.is_integer())
    if expected is int and integral and not isinstance(number, bool):
        return int(number)
    if expected in (bool, str, list) and isinstance(value, expected):
        return value
    raise GraphError(f"{where}: {value!r} ({type(value).__name__}) is not a {expected.__name__} parameter's value")


def _unknown_parameter(where: str, node: str, name: str, known: Mapping[str, type]) -> str:
    close = difflib.get_close_matches(name, list(known), n=3)
    hint = f"did you mean {', '.join(close)}?" if close else f"parameters: {sorted(known)}"
    return f"{where}: node '{node}' has no parameter '{name}' ({hint})"


def build_command(process: GraphProcess) -> ProcessCommand:
    """The process's command line; GraphError listing every problem found."""
    problems: list[str] = []

    def problem(text: str) -> None:
        problems.append(f"process '{process.name}': {text}")

    path = None
    try:
        path = find_executable(process.package, process.executable)
    except GraphError as error:
        problems.extend(f"process '{process.name}': {p}" for p in error.problems)
    arguments: list[str] = ["-r", f"__node:={process.nodes[0]}"] if len(process.nodes) == 1 else []
    # Per node: the parameters the description and the files give, with their types (for --set).
    known: dict[str, dict[str, type]] = {node: {"use_sim_time": bool} for node in process.nodes}
    for node in process.declared.keys() | process.node_parameters.keys() | process.overrides.keys():
        if node not in known:
            problem(f"no node '{node}' (nodes: {list(process.nodes)})")
    for node, types in known.items():
        types.update(process.declared.get(node, {}))
        types.update({k: _reference_type(v) for k, v in process.parameters.items()})
        types.update({k: _reference_type(v) for k, v in process.node_parameters.get(node, {}).items()})

    def reported(value: object) -> bool:
        """A file of the process's own package when that is missing: reported once, with its executable."""
        return path is None and isinstance(value, ShareFile) and value.package == process.package

    for file in process.parameter_files:
        if reported(file):
            continue
        try:
            file_path = find_share_file(file)
            for node, values in parameters_in_file(file_path, process.nodes).items():
                known[node].update({k: _reference_type(v) for k, v in values.items()})
            arguments += ["--params-file", str(file_path)]
        except GraphError as error:
            problems.extend(f"process '{process.name}': {p}" for p in error.problems)
    rules = [(node, name, value) for name, value in process.parameters.items() for node in process.nodes]
    rules += [(node, name, value) for node, values in process.node_parameters.items() for name, value in values.items()]
    for node, values in process.overrides.items():
        for name, value in values.items():
            where = f"override {node}.{name}"
            if node not in known:
                continue  # reported above
            if name not in known[node]:
                problems.append(_unknown_parameter(where, node, name, known[node]))
                continue
            try:
                rules.append((node, name, coerce_value(value, known[node][name], where)))
            except GraphError as error:
                problems.extend(error.problems)
    for node, name, value in rules:
        if reported(value):
            continue
        try:
            arguments += ["-p", f"{node}:{name}:={format_value(value)}"]
        except GraphError as error:
            problem(f"parameter {node}.{name}: {'; '.join(error.problems)}")
    if problems:
        raise GraphError(problems)
    return ProcessCommand(
        name=process.name,
        package=process.package,
        executable=process.executable,
        executable_path=path,
        ros_arguments=tuple(arguments),
        nodes=process.nodes,
        required=process.required,
    )


def build_commands(graph: Graph) -> list[ProcessCommand]:
    """Every process's command line, or one GraphError listing the problems of all of them."""
    commands, problems = [], []
    for process in graph.processes:
        try:
            commands.append(build_command(process))
        except GraphError as error:
            problems += error.problems
    if problems:
        raise GraphError([f"graph '{graph.name}': {p}" for p in problems])
    return commands
