"""The launch-free runner: start a graph's processes, watch them, stop them all.

    with GraphRunner(build_graph("robot"), log_dir=Path("runs/x/logs")) as runner:
        ...                     # the graph runs; runner.pids: process -> pid
        runner.check()          # raises ProcessExitedError if a required process exited
    runner.exits                # process -> ProcessExit (exit status, the signal it needed)

Each process runs in a process group of its own (its children are signalled with it), with
this process's environment (ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE, AMENT_PREFIX_PATH
...) plus PROCESS_ENVIRONMENT. Its output lines (stdout and stderr) are written prefixed with
its name to `echo`, and to <log_dir>/<name>.log. A watcher thread stops the graph as soon as
a required process exits (like launch's on_exit=Shutdown). Stopping sends SIGINT to every
group, SIGTERM to those left after `sigint_timeout`, then SIGABRT after `sigterm_timeout`:
a Python process stuck that long writes its threads' stacks into its log (faulthandler,
PYTHONFAULTHANDLER) and aborts, so a hang at shutdown leaves its cause behind. SIGKILL
follows for anything still left.
"""

from __future__ import annotations

import atexit
import contextlib
import logging
import os
import shlex
import signal
import subprocess
import sys
import threading
import time
import weakref
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import IO, TextIO

from curtainbot_bringup.commands import (
    PROCESS_ENVIRONMENT,
    SIGINT_TIMEOUT,
    SIGTERM_TIMEOUT,
    ProcessCommand,
    build_commands,
)
from curtainbot_bringup.exceptions import GraphError, ProcessExitedError
from curtainbot_bringup.graph import Graph

logger = logging.getLogger("curtainbot_bringup.runner")
POLL_PERIOD = 0.05  # [s] how often the watcher looks at the processes

_live_runners: weakref.WeakSet[GraphRunner] = weakref.WeakSet()


def _signal_name(number: int) -> str:
    try:
        return signal.Signals(number).name
    except ValueError:
        return f"signal {number}"


@dataclass(frozen=True)
class ProcessExit:
    """How a process ended: its exit status (negative: killed by that signal) and the last
    signal the runner had sent it (None: it exited by itself)."""

    name: str
    pid: int
    returncode: int
    signal_sent: str | None
    required: bool
    stop_duration: float | None = None  # [s] from the stop's first signal to the exit (None: by itself)

    @property
    def clean(self) -> bool:
        """Stopped by the first signal of a stop (SIGINT), with status 0 or by SIGINT itself."""
        return self.signal_sent == "SIGINT" and self.returncode in (0, -signal.SIGINT)

    def describe(self) -> str:
        code = self.returncode
        status = f"was killed by {_signal_name(-code)}" if code < 0 else f"exited with code {code}"
        cause = f" after {self.signal_sent}" if self.signal_sent else " by itself"
        kind = "required process" if self.required else "process"
        return f"{kind} '{self.name}' (pid {self.pid}) {status}{cause}"


ABORT_TIMEOUT = 2.0  # [s] for a stuck process to write its stacks after SIGABRT, before SIGKILL
DRAIN_TIMEOUT = 10.0  # [s] for the output of stopped processes to be copied (milliseconds, unless held open)


class _Process:
    def __init__(self, command: ProcessCommand, popen: subprocess.Popen, pump: threading.Thread) -> None:
        self.command, self.popen, self.pump = command, popen, pump
        self.signal_sent: str | None = None
        self.signalled_at: float | None = None  # [s] monotonic, the stop's first signal
        self.exit: ProcessExit | None = None

    def poll(self) -> ProcessExit | None:
        if self.exit is None and self.popen.poll() is not None:
            c = self.command
            took = None if self.signalled_at is None else time.monotonic() - self.signalled_at
            self.exit = ProcessExit(c.name, self.popen.pid, self.popen.returncode, self.signal_sent, c.required, took)
        return self.exit

    def signal(self, number: int) -> None:
        """Signal the whole process group (the process is its leader)."""
        if self.poll() is not None:
            return
        self.signal_sent = _signal_name(number)
        if self.signalled_at is None:
            self.signalled_at = time.monotonic()
        with contextlib.suppress(ProcessLookupError):
            os.killpg(self.popen.pid, number)


class GraphRunner:
    """Starts `graph`'s processes, watches them, stops them all (see the module's docstring).

    The command lines are built (and every problem reported as one GraphError) in the
    constructor, before any process starts. `echo`: where the prefixed output lines go
    (True: this process's stdout; False or None: only to the log files, or nowhere
    without a log_dir).
    """

    def __init__(
        self,
        graph: Graph,
        *,
        log_dir: str | Path | None = None,
        echo: TextIO | bool | None = True,
        env: Mapping[str, str] | None = None,
        sigint_timeout: float = SIGINT_TIMEOUT,
        sigterm_timeout: float = SIGTERM_TIMEOUT,
    ) -> None:
        self.graph = graph
        self.commands = build_commands(graph)
        self.log_dir = Path(log_dir) if log_dir is not None else None
        self.echo: TextIO | None = sys.stdout if echo is True else (echo or None)
        self.env = {**(os.environ if env is None else env), **PROCESS_ENVIRONMENT}
        self.sigint_timeout, self.sigterm_timeout = sigint_timeout, sigterm_timeout
        self._processes: list[_Process] = []
        self._echo_lock = threading.Lock()
        self._stop_lock = threading.Lock()
        self._stopping = False
        self._stopped = threading.Event()
        self.failure: ProcessExit | None = None  # the first required process that exited by itself
        self._watcher: threading.Thread | None = None

    # Starting ---------------------------------------------------------------------------------
    def start(self) -> GraphRunner:
        if self._processes or self._stopping:
            raise GraphError(f"graph '{self.graph.name}' was started already")
        if self.log_dir is not None:
            self.log_dir.mkdir(parents=True, exist_ok=True)
            (self.log_dir / "commands.txt").write_text(
                "".join(f"{c.name}: {shlex.join(c.argv)}\n" for c in self.commands)
            )
        _live_runners.add(self)
        for command in self.commands:
            log = open(self.log_dir / f"{command.name}.log", "w") if self.log_dir is not None else None  # noqa: SIM115
            output = subprocess.PIPE if (log is not None or self.echo is not None) else subprocess.DEVNULL
            try:
                popen = subprocess.Popen(
                    command.argv,
                    stdin=subprocess.DEVNULL,
                    stdout=output,
                    stderr=subprocess.STDOUT,
                    env=self.env,
                    start_new_session=True,  # its own process group: signalled as one, not by the terminal's ^C
                )
            except OSError as error:
                if log is not None:
                    log.close()
                self.stop()
                raise GraphError(f"process '{command.name}': cannot start {command.argv[0]}: {error}") from error
            pump = threading.Thread(
                target=self._pump, args=(command.name, popen.stdout, log), name=f"output {command.name}", daemon=True
            )
            pump.start()
            self._processes.append(_Process(command, popen, pump))
            logger.info("started %s (pid %d): %s", command.name, popen.pid, shlex.join(command.argv))
        self._watcher = threading.Thread(target=self._watch, name=f"watch {self.graph.name}", daemon=True)
        self._watcher.start()
        return self

    def __enter__(self) -> GraphRunner:
        return self.start()

    def __exit__(self, *exc_info) -> None:
        self.stop()

    def _pump(self, name: str, stream: IO[bytes] | None, log: IO[str] | None) -> None:
        """Copy one process's output lines, prefixed, to echo and to its log file."""
        if stream is None:
            return
        try:
            for raw in iter(stream.readline, b""):
                line = raw.decode(errors="replace").rstrip("\n")
                if log is not None:
                    log.write(line + "\n")
                    log.flush()
                if self.echo is not None:
                    with self._echo_lock:
                        self.echo.write(f"[{name}] {line}\n")
                        self.echo.flush()
        except (OSError, ValueError):  # echo closed under us (interpreter exit)
            pass
        finally:
            stream.close()
            if log is not None:
                log.close()

    # Watching ---------------------------------------------------------------------------------
    @property
    def pids(self) -> dict[str, int]:
        return {p.command.name: p.popen.pid for p in self._processes}

    @property
    def running(self) -> bool:
        return bool(self._processes) and not self._stopped.is_set()

    def _watch(self) -> None:
        reported: set[str] = set()
        while not self._stopping:
            for process in self._processes:
                exit = process.poll()
                if exit is None or exit.name in reported or self._stopping:
                    continue
                reported.add(exit.name)
                if exit.required:
                    logger.error("%s: stopping the graph", exit.describe())
                    self.failure = exit
                    threading.Thread(target=self.stop, name="stop on exit", daemon=True).start()
                    return
                logger.warning("%s (not required: the graph goes on)", exit.describe())
            time.sleep(POLL_PERIOD)

    def check(self) -> None:
        """Raise ProcessExitedError if a required process has exited by itself."""
        if self.failure is None:
            for process in self._processes:
                exit = process.poll()
                if exit is not None and exit.required and exit.signal_sent is None:
                    self.failure = exit
                    break
        if self.failure is not None:
            raise ProcessExitedError(self.failure)

    def wait(self, timeout: float | None = None, stop_event: threading.Event | None = None) -> ProcessExit | None:
        """Block until the graph has stopped (a required process exited: returns it), or
        `stop_event` is set, or `timeout` [s] passed (both: returns None, the graph runs on)."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while self._processes and not self._stopped.is_set():
            if stop_event is not None and stop_event.is_set():
                return None
            if deadline is not None and time.monotonic() >= deadline:
                return None
            self._stopped.wait(POLL_PERIOD)
        return self.failure

    # Stopping ---------------------------------------------------------------------------------
    @property
    def exits(self) -> dict[str, ProcessExit]:
        return {p.command.name: p.exit for p in self._processes if p.exit is not None}

    def stop(self) -> dict[str, int]:
        """Stop every process (SIGINT, then SIGTERM, SIGABRT, SIGKILL to what is left); return
        each one's exit status. Idempotent; safe from any thread."""
        with self._stop_lock:
            if not self._stopped.is_set():
                self._stopping = True
                sequence = [
                    (signal.SIGINT, self.sigint_timeout),
                    (signal.SIGTERM, self.sigterm_timeout),
                    (signal.SIGABRT, ABORT_TIMEOUT),
                    (signal.SIGKILL, 5.0),
                ]
                for step, (number, timeout) in enumerate(sequence):
                    left = [p for p in self._processes if p.poll() is None]
                    if not left:
                        break
                    if step > 0:
                        previous, waited = sequence[step - 1]
                        logger.warning(
                            "%s still running %.1f s after %s: %s",
                            ", ".join(p.command.name for p in left),
                            waited,
                            _signal_name(previous),
                            _signal_name(number),
                        )
                    for process in left:
                        process.signal(number)
                    deadline = time.monotonic() + timeout
                    # Every process polled each round (not any()'s first one): each exit is timed.
                    while [p for p in left if p.poll() is None] and time.monotonic() < deadline:
                        time.sleep(0.02)
                for process in self._processes:
                    self._kill_group_leftovers(process)
                self._drain_output()
                self._stopped.set()
                _live_runners.discard(self)
                if self._processes:
                    timed = [e for e in self.exits.values() if e.stop_duration is not None]
                    logger.info(
                        "stopped: %s%s",
                        ", ".join(f"{name} {status}" for name, status in self.statuses().items()),
                        "; signal to exit: " + ", ".join(f"{e.name} {e.stop_duration:.2f} s" for e in timed)
                        if timed
                        else "",
                    )
        return self.statuses()

    def _drain_output(self) -> None:
        """Wait until every process's output is copied: its pipe ends when the last process of
        its group has exited. Only an escaped descendant (a new session) can keep it open."""
        deadline = time.monotonic() + DRAIN_TIMEOUT
        for process in self._processes:
            process.pump.join(timeout=max(0.0, deadline - time.monotonic()))
        left = [p.command.name for p in self._processes if p.pump.is_alive()]
        if left:
            logger.warning(
                "output of %s still open %.0f s after the stop (a descendant outside its process group?): "
                "its last lines may be missing",
                ", ".join(left),
                DRAIN_TIMEOUT,
            )

    def statuses(self) -> dict[str, int]:
        return {name: exit.returncode for name, exit in self.exits.items()}

    @staticmethod
    def _kill_group_leftovers(process: _Process) -> None:
        """A child that outlived its group leader (the process) goes with it."""
        if process.poll() is None:
            return
        try:
            os.killpg(process.popen.pid, signal.SIGKILL)
            logger.warning("killed what was left of %s's process group", process.command.name)
        except (ProcessLookupError, PermissionError):
            pass


@atexit.register
def _stop_live_runners() -> None:
    """An interpreter that exits with a graph running (a test that failed) leaves nothing behind."""
    for runner in list(_live_runners):
        runner.stop()
