"""The run_graph executable on the real robot graph (its CAN interface overridden to
python-can's virtual bus, as there is no CAN here): SIGINT stops everything with exit 0 and
leaves no process; a node that dies (refusing its parameters) stops the graph with exit 1
and its name; a missing executable is named, exit 2, before anything starts."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import time
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_prefix
from process_helpers import is_gone, stop_process, wait_for_text, wait_until_gone

from curtainbot_bringup.graph_probe import wait_for_nodes

pytestmark = pytest.mark.ros

ROBOT_HERE = ["robot", "--set", "hydraulics_driver.interface=virtual", "--set", "wbc.rate=100"]
# The last line each node's constructor logs: the node is set up (and about to spin).
STARTED_LINES = {"wbc": "wbc at 100 Hz", "hydraulics_driver": "hydraulics_driver on virtual"}
UP_TIMEOUT = 60.0  # [s] a bound, not an expectation: 3.4-8 s here at load 2.5-7


GRAPH_NODES = ("hydraulics_driver", "base_estimator", "wbc", "planner")


@pytest.fixture(autouse=True)
def no_graph_left(probe):
    """Each test starts on an empty graph: a node of the previous test's graph that a new
    participant still discovers (seen under load: a new driver refused to start, its name
    taken) would make this test's node refuse. Nothing of ours for 1.5 s, within 30 s."""
    node, _ = probe
    deadline = time.monotonic() + 30.0
    clear_since = time.monotonic()
    while time.monotonic() - clear_since < 1.5:
        if {name for name, _ in node.get_node_names_and_namespaces()} & set(GRAPH_NODES):
            clear_since = time.monotonic()
        assert time.monotonic() < deadline, f"nodes of an earlier graph still on it: {node.get_node_names()}"
        time.sleep(0.05)


def wait_until_running(node, log_dir, timeout: float) -> list[str]:
    """Wait until every node of the robot graph has finished its constructor; return what is
    not there yet. Being on the graph is not enough: a node is discovered from its first
    line, and the WBC then builds its controller for seconds (2 s measured at load 7): a
    SIGINT in that window stops it before it has logged anything."""
    deadline = time.monotonic() + timeout
    missing = [f"node {name}" for name in sorted(wait_for_nodes(node, GRAPH_NODES, timeout))]
    for process, line in STARTED_LINES.items():
        if not wait_for_text(log_dir / f"{process}.log", line, max(0.0, deadline - time.monotonic())):
            missing.append(f"{process}'s line {line!r}")
    # The planner logs nothing at start: its action servers are the last thing it creates.
    while "/install_panel/_action/send_goal" not in _services(node, "planner"):
        if time.monotonic() >= deadline:
            missing.append("planner's install_panel action")
            break
        time.sleep(0.05)
    return missing


def _services(node, name: str) -> set[str]:
    try:
        return {service for service, _ in node.get_service_names_and_types_by_node(name, "/")}
    except Exception:  # not discovered yet (rclpy raises NodeNameNonExistentError)
        return set()


def started_pids(output: str) -> dict[str, int]:
    return {name: int(pid) for name, pid in re.findall(r"\[run_graph\] started (\S+) \(pid (\d+)\)", output)}


def stop(runner: subprocess.Popen) -> None:
    """After a failed test: SIGINT, so that run_graph stops its processes (a SIGKILL would leave
    them running, on this run's domain, for every later test to meet); SIGKILL only if it hangs."""
    stop_process(runner, timeout=60.0)


def start(run_graph, arguments: list[str], output_path) -> tuple[subprocess.Popen, object]:
    output = open(output_path, "w")  # noqa: SIM115 (closed by the caller)
    process = subprocess.Popen([str(run_graph), *arguments], stdout=output, stderr=subprocess.STDOUT)
    return process, output


def test_sigint_stops_the_graph_cleanly_and_leaves_no_process(tmp_path, run_graph, probe) -> None:
    node, _ = probe
    logs = tmp_path / "logs"
    runner, output = start(run_graph, [*ROBOT_HERE, "--log-dir", str(logs)], tmp_path / "out.txt")
    try:
        missing = wait_until_running(node, logs, UP_TIMEOUT)
        text = (tmp_path / "out.txt").read_text()
        assert not missing, f"not up: {missing}\n{text[-3000:]}"
        pids = started_pids(text)
        assert set(pids) == set(GRAPH_NODES)
        assert not any(is_gone(pid) for pid in pids.values())
        runner.send_signal(signal.SIGINT)
        # A bound on the whole stop sequence (SIGINT 5 s, SIGTERM 5 s, SIGABRT 2 s, SIGKILL), not its speed.
        assert runner.wait(timeout=60.0) == 0, (tmp_path / "out.txt").read_text()[-3000:]
    finally:
        stop(runner)
        output.close()
    text = (tmp_path / "out.txt").read_text()
    assert "SIGINT received: stopping the graph" in text
    assert "stopped: hydraulics_driver 0, base_estimator 0, wbc 0, planner 0" in text
    assert wait_until_gone(pids.values(), timeout=10.0)
    # Every node stopped within 5 s of its SIGINT (none waited for SIGTERM), as run_graph
    # measured it from the signal to the exit: the processes' stop, not the test's scheduling.
    took = {
        name: float(t) for name, t in re.findall(r"(\w+) ([\d.]+) s", text.split("signal to exit: ")[-1].split("\n")[0])
    }
    assert set(took) == set(GRAPH_NODES), text[-2000:]
    assert max(took.values()) < 5.0, took
    # Each process's output, prefixed, on run_graph's output and in its own log file.
    assert "[wbc] " in text and "wbc at 100 Hz" in (logs / "wbc.log").read_text()
    assert (
        "[hydraulics_driver] " in text
        and "hydraulics_driver on virtual" in (logs / "hydraulics_driver.log").read_text()
    )


@pytest.mark.timeout(400)  # the graph up (<= 60 s), a second planner's start (<= 120 s), the stop
def test_a_second_planner_refuses_to_start_while_the_graph_runs(tmp_path, run_graph, probe) -> None:
    """Two planners of one name both accepted and executed one goal (issue 13): the second
    one now exits before it spins, naming the node; the graph's own planner runs on."""
    node, _ = probe
    logs = tmp_path / "logs"
    runner, output = start(run_graph, [*ROBOT_HERE, "--log-dir", str(logs)], tmp_path / "out.txt")
    try:
        missing = wait_until_running(node, logs, UP_TIMEOUT)
        assert not missing, f"not up: {missing}\n{(tmp_path / 'out.txt').read_text()[-3000:]}"
        planner = Path(get_package_prefix("curtainbot_planner")) / "lib" / "curtainbot_planner" / "planner"
        second = subprocess.Popen([str(planner)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        try:
            text, _ = second.communicate(timeout=2 * UP_TIMEOUT)
        except subprocess.TimeoutExpired:
            second.send_signal(signal.SIGINT)  # it missed the graph's planner and spins: stop it cleanly
            text, _ = second.communicate(timeout=30.0)
            pytest.fail(f"a second planner started beside the graph's:\n{text[-3000:]}")
        assert second.returncode == 1, text
        assert "DuplicateNodeError: node /planner is already on the graph (2 nodes" in text
        assert runner.poll() is None  # the graph's planner is untouched
        runner.send_signal(signal.SIGINT)
        assert runner.wait(timeout=60.0) == 0, (tmp_path / "out.txt").read_text()[-3000:]
    finally:
        stop(runner)
        output.close()


def test_a_node_that_dies_stops_the_graph_with_its_name(tmp_path, run_graph) -> None:
    # wbc refuses a negative stale_timeout at start-up and exits with status 1.
    runner, output = start(run_graph, [*ROBOT_HERE, "--set", "wbc.stale_timeout=-1.0"], tmp_path / "out.txt")
    try:
        status = runner.wait(timeout=60.0)
    finally:
        stop(runner)
        output.close()
    text = (tmp_path / "out.txt").read_text()
    assert status == 1, text[-3000:]
    assert re.search(r"graph 'robot' failed: required process 'wbc' \(pid \d+\) exited with code 1 by itself", text)
    assert "stale_timeout (-1.0) must be positive" in text  # the node's own reason, prefixed [wbc]
    pids = started_pids(text)
    assert set(pids) == set(GRAPH_NODES)
    assert wait_until_gone(pids.values(), timeout=10.0)


def test_a_missing_executable_is_named_and_nothing_starts(tmp_path, run_graph) -> None:
    # A workspace without the simulation and the recorder: their prefixes off the ament index.
    prefixes = os.environ["AMENT_PREFIX_PATH"].split(os.pathsep)
    kept = [p for p in prefixes if not p.rstrip("/").endswith(("curtainbot_sim", "curtainbot_bags"))]
    assert len(kept) == len(prefixes) - 2
    result = subprocess.run(
        [str(run_graph), "sim", "--record", str(tmp_path / "bag")],
        capture_output=True,
        text=True,
        timeout=30,
        env={**os.environ, "AMENT_PREFIX_PATH": os.pathsep.join(kept)},
    )
    assert result.returncode == 2
    assert "process 'machine': executable 'machine' of package 'curtainbot_sim' not found" in result.stderr
    assert "process 'bag_recorder': executable 'bag_recorder' of package 'curtainbot_bags' not found" in result.stderr
    assert "started" not in result.stderr + result.stdout
