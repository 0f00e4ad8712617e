"""GraphRunner with real processes: the graph's nodes come up over DDS with the parameters
of their files, on the simulated clock; a killed process stops the graph, named; a process
that ignores SIGINT gets SIGTERM, and its children go with it."""

from __future__ import annotations

import os
import signal
import sys
import time
from pathlib import Path

import pytest
import yaml
from ament_index_python.packages import get_package_share_directory
from builtin_interfaces.msg import Time
from process_helpers import is_gone
from rosgraph_msgs.msg import Clock

from curtainbot_bringup.exceptions import ProcessExitedError
from curtainbot_bringup.graph import Graph, GraphProcess, apply_overrides, planner_process, wbc_process
from curtainbot_bringup.graph_probe import read_parameters, wait_for_nodes
from curtainbot_bringup.runner import GraphRunner
from curtainbot_msgs.msg import JointCommand

pytestmark = pytest.mark.ros

SIM_START = 1000.0  # [s] the simulated clock the test publishes starts here (wall clock: ~1.7e9 s)


def wait_gone(pids, timeout: float = 3.0) -> bool:
    deadline = time.monotonic() + timeout
    while not all(is_gone(pid) for pid in pids) and time.monotonic() < deadline:
        time.sleep(0.05)
    return all(is_gone(pid) for pid in pids)


def test_graph_runs_with_its_files_on_sim_time_and_stops_when_a_process_dies(
    tmp_path, probe, hydraulics_sim, file_parameters
) -> None:
    node, executor = probe
    graph = Graph("test", (hydraulics_sim, wbc_process(True), planner_process(True)))
    graph = apply_overrides(graph, ["wbc.rate=100", "planner.rate=50"])  # lighter than 500 / 100 Hz here
    sim_time = [SIM_START]

    def publish_clock() -> None:
        sim_time[0] += 0.01
        seconds = int(sim_time[0])
        node.clock_publisher.publish(Clock(clock=Time(sec=seconds, nanosec=int((sim_time[0] - seconds) * 1e9))))

    node.clock_publisher = node.create_publisher(Clock, "/clock", 10)
    node.create_timer(0.01, publish_clock)
    commands = []
    node.create_subscription(JointCommand, "joint_commands", commands.append, 10)

    with GraphRunner(graph, log_dir=tmp_path, echo=False) as runner:
        pids = runner.pids
        assert set(pids) == {"machine", "wbc", "planner"}
        missing = wait_for_nodes(node, ["simulated_machine", "hydraulics_driver", "wbc", "planner"], timeout=40.0)
        assert not missing, f"not up: {missing}; logs: {[p.read_text()[-600:] for p in tmp_path.glob('*.log')]}"

        planner = read_parameters(node, executor, "planner", timeout=10.0)
        expected = file_parameters("curtainbot_planner", "config/planner.yaml", "planner")
        assert {k: planner[k] for k in expected if k != "rate"} == {k: v for k, v in expected.items() if k != "rate"}
        assert planner["rate"] == 50.0 and planner["use_sim_time"] is True

        driver = read_parameters(node, executor, "hydraulics_driver", timeout=10.0)
        expected = file_parameters("curtainbot_hydraulics", "config/hydraulics.yaml", "hydraulics_driver")
        assert {k: driver[k] for k in expected} == expected and driver["use_sim_time"] is True

        wbc = read_parameters(node, executor, "wbc", timeout=10.0)
        wbc_yaml = Path(get_package_share_directory("curtainbot_wbc")) / "config" / "wbc.yaml"
        assert wbc["wbc_config"] == str(wbc_yaml) and wbc["use_sim_time"] is True
        assert wbc["rate"] == 100.0
        assert wbc["stale_timeout"] == yaml.safe_load(wbc_yaml.read_text())["stale_timeout"]  # read from the file

        # The wbc's commands are stamped on the simulated clock, not the wall clock.
        deadline = time.monotonic() + 10.0
        while not commands and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.02)
        assert commands, "no joint_commands on the simulated clock"
        stamp = commands[-1].header.stamp.sec + 1e-9 * commands[-1].header.stamp.nanosec
        assert SIM_START < stamp <= sim_time[0] + 1e-6

        runner.check()  # all running
        os.kill(pids["wbc"], signal.SIGKILL)
        failure = runner.wait(timeout=20.0)
        assert failure is not None and failure.name == "wbc" and failure.returncode == -signal.SIGKILL
        with pytest.raises(ProcessExitedError, match=r"required process 'wbc' \(pid \d+\) was killed by SIGKILL"):
            runner.check()
    statuses = runner.stop()
    assert statuses == {"machine": 0, "wbc": -signal.SIGKILL, "planner": 0}
    assert runner.exits["planner"].clean and runner.exits["machine"].clean
    assert wait_gone(pids.values())
    assert "wbc at 100 Hz" in (tmp_path / "wbc.log").read_text()
    assert "hydraulics_sim" in (tmp_path / "commands.txt").read_text()


STUBBORN = """#!{python}
import os, signal, subprocess, sys, time
signal.signal(signal.SIGINT, signal.SIG_IGN)  # a process that does not stop on SIGINT
child = subprocess.Popen(["sleep", "60"])  # in its process group
print("child", child.pid, flush=True)
time.sleep(60)
"""


def _install_executable(tmp_path, monkeypatch, source: str) -> GraphProcess:
    """A package of the test's own in an ament prefix of its own, with one real executable."""
    prefix = tmp_path / "prefix"
    (prefix / "share" / "ament_index" / "resource_index" / "packages").mkdir(parents=True)
    (prefix / "share" / "ament_index" / "resource_index" / "packages" / "stubborn_pkg").touch()
    executable = prefix / "lib" / "stubborn_pkg" / "stubborn"
    executable.parent.mkdir(parents=True)
    executable.write_text(source.format(python=sys.executable))
    executable.chmod(0o755)
    monkeypatch.setenv("AMENT_PREFIX_PATH", f"{prefix}:{os.environ['AMENT_PREFIX_PATH']}")
    return GraphProcess("stubborn", "stubborn_pkg", "stubborn", ("stubborn",))


def test_a_process_that_ignores_sigint_is_terminated_with_its_children(tmp_path, monkeypatch) -> None:
    process = _install_executable(tmp_path, monkeypatch, STUBBORN)
    log = tmp_path / "logs" / "stubborn.log"
    with GraphRunner(Graph("test", (process,)), log_dir=log.parent, echo=False, sigint_timeout=0.5) as runner:
        deadline = time.monotonic() + 10.0
        while "child" not in log.read_text() and time.monotonic() < deadline:
            time.sleep(0.05)
        child = int(log.read_text().split()[1])
        started = time.monotonic()
        statuses = runner.stop()
        took = time.monotonic() - started
    assert statuses == {"stubborn": -signal.SIGTERM}
    exit = runner.exits["stubborn"]
    assert exit.signal_sent == "SIGTERM" and not exit.clean
    assert 0.5 <= took < 3.0
    assert wait_gone([child, runner.pids["stubborn"]])


HUNG = """#!{python}
import signal, time
for number in (signal.SIGINT, signal.SIGTERM):  # a process stuck at shutdown
    signal.signal(number, signal.SIG_IGN)
def wait_for_a_lock_that_never_comes():
    print("waiting", flush=True)
    time.sleep(60)
wait_for_a_lock_that_never_comes()
"""


def test_a_process_that_ignores_sigterm_leaves_its_stack_in_its_log(tmp_path, monkeypatch) -> None:
    process = _install_executable(tmp_path, monkeypatch, HUNG)
    log = tmp_path / "logs" / "stubborn.log"
    graph = Graph("test", (process,))
    with GraphRunner(graph, log_dir=log.parent, echo=False, sigint_timeout=0.3, sigterm_timeout=0.3) as runner:
        deadline = time.monotonic() + 10.0
        while "waiting" not in log.read_text() and time.monotonic() < deadline:
            time.sleep(0.05)
        statuses = runner.stop()
    assert statuses == {"stubborn": -signal.SIGABRT}
    assert runner.exits["stubborn"].signal_sent == "SIGABRT"
    text = log.read_text()
    assert "Fatal Python error: Aborted" in text and "in wait_for_a_lock_that_never_comes" in text, text
