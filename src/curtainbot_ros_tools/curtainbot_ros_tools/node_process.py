"""A node process's life: rclpy spun until SIGINT or SIGTERM, then stopped by the main thread
alone, in order: out of the executor, the executor shut down, the process's own last acts (the
driver's HOLD, the recorder's bag), the nodes destroyed, the context shut down.

rclpy's own signal handler shuts the context down from a thread of its own while the main
thread is still in the executor or already destroying its nodes: the executor raised out of a
wait set or a message's take, and once a wbc's `destroy_node` never returned (its stop needed
SIGABRT). Here a stop signal sets the process's `stop`; only while the process has not begun
to spin (a node still being built, or looking for its name on the graph) does it also raise
KeyboardInterrupt, so that such a process stops at once too."""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager

import rclpy
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
SPIN_PERIOD = 0.1  # [s] the executor's longest wait: how late a stop is seen


class ProcessStop:
    """The process's stop: set by SIGINT or SIGTERM."""

    def __init__(self) -> None:
        self._event = threading.Event()
        self.interrupts = True  # a stop signal also raises KeyboardInterrupt (until the spin begins)

    def is_set(self) -> bool:
        return self._event.is_set()

    def on_signal(self, number: int, frame: object) -> None:
        self._event.set()
        if self.interrupts:
            raise KeyboardInterrupt


@contextmanager
def ros_process(args: Sequence[str] | None = None) -> Iterator[ProcessStop]:
    """rclpy initialised, with the stop signals handled by the ProcessStop this yields (rclpy's
    own handler off); a KeyboardInterrupt before the spin ends the block as a stop; the context
    is shut down and the signals' handlers restored on the way out."""
    stop = ProcessStop()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    previous = {number: signal.signal(number, stop.on_signal) for number in STOP_SIGNALS}
    try:
        yield stop
    except KeyboardInterrupt:
        pass
    finally:
        rclpy.try_shutdown()
        for number, handler in previous.items():
            signal.signal(number, handler)


def spin_until_stopped(nodes: Node | Sequence[Node], stop: ProcessStop, executor: Executor | None = None) -> None:
    """Spin `nodes` until `stop` is set or the context is shut down. The executor is shut
    down on the way out (no callback runs after this returns); the nodes are the caller's."""
    stop.interrupts = False  # from here a stop signal only sets it: the loop below reads it
    executor = executor or SingleThreadedExecutor()
    for node in [nodes] if isinstance(nodes, Node) else nodes:
        executor.add_node(node)
    try:
        while not stop.is_set() and executor.context.ok():
            executor.spin_once(timeout_sec=SPIN_PERIOD)
    except ExternalShutdownException:
        pass
    finally:
        # rclpy 7.1 (Jazzy): Executor.shutdown does not wait for the callbacks in flight (it
        # skips its wait once it has marked itself shut down), and a MultiThreadedExecutor's
        # thread pool runs on. Its callbacks are finished first, so that none runs while the
        # caller destroys the nodes (and none takes from the executor's guard condition,
        # destroyed by its shutdown). A callback that waits for something (an action's execute
        # loop) must watch `stop` as well as the context, which is still up here.
        pool = getattr(executor, "_executor", None)
        if isinstance(pool, ThreadPoolExecutor):
            pool.shutdown(wait=True)
        executor.shutdown()
