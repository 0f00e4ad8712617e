"""A node process stops on SIGINT or SIGTERM in order, in its main thread: out of the executor,
the executor shut down with no callback in flight, then the node destroyed and the context shut
down; a stop while a node is still being built ends the process at once, without spinning; a
callback's exception ends the process with its error."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap

import pytest
from process_helpers import stop_process, wait_for_text

pytestmark = [pytest.mark.ros, pytest.mark.timeout(120)]

CHILD = textwrap.dedent(
    """
    import sys, threading, time
    from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor
    from rclpy.node import Node
    from curtainbot_ros_tools.node_process import ros_process, spin_until_stopped

    executor_kind, mode = sys.argv[1], sys.argv[2]
    in_flight = threading.Semaphore(0)
    calls = []

    def slow_callback():
        if not calls:
            print("spinning", flush=True)  # from inside the spin: a stop from now on only sets the flag
        in_flight.release()
        calls.append(time.monotonic())
        time.sleep(0.05)  # a callback that takes a while: the stop must wait for it
        in_flight.acquire()
        if mode == "raise" and len(calls) == 5:
            raise RuntimeError("a callback failed")

    with ros_process() as stop:
        node = Node("stopping_node")
        node.create_timer(0.01, slow_callback)
        if mode == "stop_first":
            print("constructing", flush=True)
            time.sleep(60.0)  # the signal comes while the node is still being made
            print("built", flush=True)
        executor = MultiThreadedExecutor(num_threads=3) if executor_kind == "multi" else SingleThreadedExecutor()
        spin_until_stopped(node, stop, executor)
        busy = in_flight.acquire(blocking=False)
        count = len(calls)
        time.sleep(0.3)
        print(f"executor shut down: in flight {int(busy)}, calls after {len(calls) - count}", flush=True)
        node.destroy_node()
        print("node destroyed", flush=True)
    print("context shut down", flush=True)
    """
)


def start(tmp_path, executor: str, mode: str) -> tuple[subprocess.Popen, object]:
    output = tmp_path / "child.txt"
    process = subprocess.Popen(
        [sys.executable, "-c", CHILD, executor, mode], stdout=output.open("w"), stderr=subprocess.STDOUT
    )
    return process, output


@pytest.mark.parametrize("executor", ["single", "multi"])
@pytest.mark.parametrize("number", [signal.SIGINT, signal.SIGTERM])
def test_a_stop_signal_stops_the_process_in_order(tmp_path, executor: str, number: int) -> None:
    process, output = start(tmp_path, executor, "run")
    try:
        assert wait_for_text(output, "spinning", 30.0), output.read_text()
        process.send_signal(number)
        assert process.wait(timeout=30.0) == 0, output.read_text()
    finally:
        stop_process(process, timeout=10.0)
    lines = output.read_text().splitlines()
    assert lines[-3:] == ["executor shut down: in flight 0, calls after 0", "node destroyed", "context shut down"]


@pytest.mark.parametrize("number", [signal.SIGINT, signal.SIGTERM])
def test_a_stop_while_the_node_is_built_ends_the_process_at_once(tmp_path, number: int) -> None:
    process, output = start(tmp_path, "single", "stop_first")
    try:
        assert wait_for_text(output, "constructing", 30.0), output.read_text()
        process.send_signal(number)
        assert process.wait(timeout=30.0) == 0, output.read_text()  # not the 60 s of its construction
    finally:
        stop_process(process, timeout=10.0)
    text = output.read_text()
    assert "built" not in text and "spinning" not in text and text.rstrip().endswith("context shut down"), text


@pytest.mark.parametrize("executor", ["single", "multi"])
def test_a_callbacks_exception_ends_the_process_with_its_error(tmp_path, executor: str) -> None:
    process, output = start(tmp_path, executor, "raise")
    try:
        code = process.wait(timeout=30.0)
    finally:
        stop_process(process, timeout=10.0)
    text = output.read_text()
    assert code == 1 and "RuntimeError: a callback failed" in text, text
    assert "context shut down" not in text  # the exception left the with block, after its clean-up
