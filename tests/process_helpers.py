"""Helpers for tests that start processes: is a process (and its group) gone, has it said
something yet. Bounded waits on conditions, never a sleep followed by an assertion."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from collections.abc import Iterable
from pathlib import Path


def is_gone(pid: int) -> bool:
    """No process group of that id is left, and the process itself is gone or a zombie."""
    try:
        os.killpg(pid, 0)
        return False
    except ProcessLookupError:
        pass
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] == "Z"
    except FileNotFoundError:
        return True


def wait_for_text(path: Path, text: str, timeout: float) -> bool:
    """Wait until the file at `path` (a process's log, written as it goes) contains `text`,
    or `timeout` [s] passes; return whether it does."""
    deadline = time.monotonic() + timeout
    while True:
        found = path.is_file() and text in path.read_text(errors="replace")
        if found or time.monotonic() >= deadline:
            return found
        time.sleep(0.05)


def stop_process(process: subprocess.Popen, timeout: float, kill_timeout: float = 10.0) -> None:
    """SIGINT, so that the process stops cleanly (a ROS node leaves the graph, run_graph stops
    its children); SIGKILL only if it has not stopped within `timeout` [s]."""
    if process.poll() is not None:
        return
    process.send_signal(signal.SIGINT)
    try:
        process.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait(timeout=kill_timeout)


def wait_until_gone(pids: Iterable[int], timeout: float) -> bool:
    """Wait until every process (and its group) of `pids` is gone, or `timeout` [s] passes."""
    pids = list(pids)
    deadline = time.monotonic() + timeout
    while not all(is_gone(pid) for pid in pids) and time.monotonic() < deadline:
        time.sleep(0.05)
    return all(is_gone(pid) for pid in pids)
