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

import pytest
from process_helpers import is_gone

from curtainbot_bringup.graph_probe import wait_for_nodes

pytestmark = pytest.mark.ros

ROBOT_HERE = ["robot", "--set", "hydraulics_driver.interface=virtual", "--set", "wbc.rate=100"]


def started_pids(output: str) -> dict[str, int]:
    return {name: int(pid) for name, pid in re.findall(r"\[run_graph\] started (\S+) \(pid (\d+)\)", output)}


def start(run_graph, arguments: list[str], output_path) -> tuple[subprocess.Popen, object]:
    output = open(output_path, "w")  # noqa: SIM115 (closed by the caller)
    process = subprocess.Popen([str(run_graph), *arguments], stdout=output, stderr=subprocess.STDOUT)
    return process, output


def test_sigint_stops_the_graph_cleanly_and_leaves_no_process(tmp_path, run_graph, probe) -> None:
    node, _ = probe
    runner, output = start(run_graph, [*ROBOT_HERE, "--log-dir", str(tmp_path / "logs")], tmp_path / "out.txt")
    try:
        missing = wait_for_nodes(node, ["hydraulics_driver", "wbc", "planner"], timeout=40.0)
        text = (tmp_path / "out.txt").read_text()
        assert not missing, f"not up: {missing}\n{text[-3000:]}"
        pids = started_pids(text)
        assert set(pids) == {"hydraulics_driver", "wbc", "planner"}
        assert not any(is_gone(pid) for pid in pids.values())
        runner.send_signal(signal.SIGINT)
        started = time.monotonic()
        assert runner.wait(timeout=20.0) == 0, (tmp_path / "out.txt").read_text()[-3000:]
        took = time.monotonic() - started
    finally:
        if runner.poll() is None:
            runner.kill()
        output.close()
    text = (tmp_path / "out.txt").read_text()
    assert "SIGINT received: stopping the graph" in text
    assert "stopped: hydraulics_driver 0, wbc 0, planner 0" in text
    assert all(is_gone(pid) for pid in pids.values())
    assert took < 5.0  # every node stopped on SIGINT, none waited for SIGTERM
    # Each process's output, prefixed, on run_graph's output and in its own log file.
    assert "[wbc] " in text and "wbc at 100 Hz" in (tmp_path / "logs" / "wbc.log").read_text()
    assert "hydraulics_driver on virtual" in (tmp_path / "logs" / "hydraulics_driver.log").read_text()


def test_a_node_that_dies_stops_the_graph_with_its_name(tmp_path, run_graph) -> None:
    # wbc refuses a negative stale_timeout at start-up and exits with status 1.
    runner, output = start(run_graph, [*ROBOT_HERE, "--set", "wbc.stale_timeout=-1.0"], tmp_path / "out.txt")
    try:
        status = runner.wait(timeout=60.0)
    finally:
        if runner.poll() is None:
            runner.kill()
        output.close()
    text = (tmp_path / "out.txt").read_text()
    assert status == 1, text[-3000:]
    assert re.search(r"graph 'robot' failed: required process 'wbc' \(pid \d+\) exited with code 1 by itself", text)
    assert "stale_timeout (-1.0) must be positive" in text  # the node's own reason, prefixed [wbc]
    pids = started_pids(text)
    assert set(pids) == {"hydraulics_driver", "wbc", "planner"}
    assert all(is_gone(pid) for pid in pids.values())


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
