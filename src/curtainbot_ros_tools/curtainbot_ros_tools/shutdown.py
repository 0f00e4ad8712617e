"""Telling a SIGINT's stop from a failure when the executor raises RuntimeError.

rclpy's signal handler shuts the context down from a thread of its own, so the executor can
raise out of a wait set or a message's take (a KeyboardInterrupt inside pybind11's argument
conversion: "Unable to convert call argument") a moment before the context reads as shut
down. The context's own state, given that moment, is the answer: not the error's text."""

from __future__ import annotations

import time

import rclpy

SHUTDOWN_GRACE = 0.5  # [s] rclpy's signal thread shuts the context down within a few ms


def shutting_down(context=None, grace: float = SHUTDOWN_GRACE) -> bool:
    """True when the context is shut down, or is within `grace` [s]: the RuntimeError was a stop."""
    deadline = time.monotonic() + grace
    while rclpy.ok(context=context):
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.005)
    return True
