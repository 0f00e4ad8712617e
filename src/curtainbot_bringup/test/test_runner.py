"""GraphRunner with real processes: the graph's nodes come up over DDS with the parameters
of their files, on the simulated clock; a killed process stops the graph, named; a process
that ignores SIGINT gets SIGTERM, and its children go with it."""

from __future__ import annotations

import io
import os
import signal
import sys
import time
from pathlib import Path

import pytest
import yaml
from ament_index_python.packages import get_package_share_directory
from builtin_interfaces.msg import Time
from process_helpers import wait_for_text, wait_until_gone
from rosgraph_msgs.msg import Clock

from curtainbot_bringup.exceptions import ProcessExitedError
from curtainbot_bringup.graph import Graph, GraphProcess, apply_overrides, planner_process, wbc_process
from curtainbot_bringup.graph_probe import read_parameters, wait_for_nodes
from curtainbot_bringup.runner import GraphRunner
from curtainbot_msgs.msg import JointCommand

pytestmark = pytest.mark.ros

SIM_START = 1000.0  # [s] the simulated clock the test publishes starts here (wall clock: ~1.7e9 s)


UP_TIMEOUT = 60.0  # [s] bounds on conditions, not expectations (a loaded 2-core machine)
ANSWER_TIMEOUT = 30.0  # [s] the WBC answers only once its controller is built: seconds after it is discovered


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
        missing = wait_for_nodes(node, ["simulated_machine", "hydraulics_driver", "wbc", "planner"], UP_TIMEOUT)
        assert not missing, f"not up: {missing}; logs: {[p.read_text()[-600:] for p in tmp_path.glob('*.log')]}"

        planner = read_parameters(node, executor, "planner", timeout=ANSWER_TIMEOUT)
        expected = file_parameters("curtainbot_planner", "config/planner.yaml", "planner")
        assert {k: planner[k] for k in expected if k != "rate"} == {k: v for k, v in expected.items() if k != "rate"}
        assert planner["rate"] == 50.0 and planner["use_sim_time"] is True

        driver = read_parameters(node, executor, "hydraulics_driver", timeout=ANSWER_TIMEOUT)
        expected = file_parameters("curtainbot_hydraulics", "config/hydraulics.yaml", "hydraulics_driver")
        assert {k: driver[k] for k in expected} == expected and driver["use_sim_time"] is True

        wbc = read_parameters(node, executor, "wbc", timeout=ANSWER_TIMEOUT)
        wbc_yaml = Path(get_package_share_directory("curtainbot_wbc")) / "config" / "wbc.yaml"
        assert wbc["wbc_config"] == str(wbc_yaml) and wbc["use_sim_time"] is True
        assert wbc["rate"] == 100.0
        assert wbc["stale_timeout"] == yaml.safe_load(wbc_yaml.read_text())["stale_timeout"]  # read from the file

        # The wbc's commands are stamped on the simulated clock, not the wall clock.
        deadline = time.monotonic() + ANSWER_TIMEOUT
        while not commands and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.02)
        assert commands, "no joint_commands on the simulated clock"
        stamp = commands[-1].header.stamp.sec + 1e-9 * commands[-1].header.stamp.nanosec
        assert SIM_START < stamp <= sim_time[0] + 1e-6

        runner.check()  # all running
        os.kill(pids["wbc"], signal.SIGKILL)
        failure = runner.wait(timeout=60.0)  # the others' stop: SIGINT, then SIGTERM after 5 s ...
        assert failure is not None and failure.name == "wbc" and failure.returncode == -signal.SIGKILL
        with pytest.raises(ProcessExitedError, match=r"required process 'wbc' \(pid \d+\) was killed by SIGKILL"):
            runner.check()
    statuses = runner.stop()
    assert statuses == {"machine": 0, "wbc": -signal.SIGKILL, "planner": 0}
    assert runner.exits["planner"].clean and runner.exits["machine"].clean
    assert runner.exits["wbc"].stop_duration is None  # it died by itself, before any stop signal
    assert all(0.0 <= runner.exits[name].stop_duration < 5.0 for name in ("planner", "machine"))
    assert wait_until_gone(pids.values(), timeout=10.0)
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
        assert wait_for_text(log, "child", UP_TIMEOUT)
        child = int(log.read_text().split()[1])
        statuses = runner.stop()
    assert statuses == {"stubborn": -signal.SIGTERM}
    exit = runner.exits["stubborn"]
    # SIGTERM came after the SIGINT timeout (a lower bound the runner guarantees), and ended it:
    # no SIGABRT was needed.
    assert exit.signal_sent == "SIGTERM" and not exit.clean
    assert exit.stop_duration >= 0.5
    assert wait_until_gone([child, runner.pids["stubborn"]], timeout=10.0)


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
        assert wait_for_text(log, "waiting", UP_TIMEOUT)
        statuses = runner.stop()
    assert statuses == {"stubborn": -signal.SIGABRT}
    assert runner.exits["stubborn"].signal_sent == "SIGABRT"
    text = log.read_text()
    assert "Fatal Python error: Aborted" in text and "in wait_for_a_lock_that_never_comes" in text, text


TALKER = """#!{python}
import signal, sys, time
def goodbye(number, frame):
    for k in range(200):  # a burst at shutdown, as a node's last log lines
        print("bye", k, flush=True)
    sys.exit(0)
signal.signal(signal.SIGINT, goodbye)
print("ready", flush=True)
time.sleep(60)
"""


def test_the_output_a_process_writes_on_sigint_is_forwarded_prefixed_before_stop_returns(tmp_path, monkeypatch) -> None:
    process = _install_executable(tmp_path, monkeypatch, TALKER)
    log = tmp_path / "logs" / "stubborn.log"
    echo = io.StringIO()
    with GraphRunner(Graph("test", (process,)), log_dir=log.parent, echo=echo) as runner:
        assert wait_for_text(log, "ready", UP_TIMEOUT)
        statuses = runner.stop()
    assert statuses == {"stubborn": 0} and runner.exits["stubborn"].clean
    lines = echo.getvalue().splitlines()
    assert lines == ["[stubborn] ready", *(f"[stubborn] bye {k}" for k in range(200))]
    assert log.read_text().splitlines() == [line.removeprefix("[stubborn] ") for line in lines]
