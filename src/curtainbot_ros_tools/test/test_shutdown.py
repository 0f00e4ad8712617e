"""shutting_down: the context's state decides whether the executor's RuntimeError was a stop."""

from __future__ import annotations

import threading
import time

import pytest
import rclpy
from rclpy.context import Context

from curtainbot_ros_tools.shutdown import shutting_down

pytestmark = pytest.mark.timeout(30)


def test_a_context_shut_down_a_moment_later_is_a_stop_and_one_that_stays_up_is_not() -> None:
    context = Context()
    rclpy.init(context=context)
    try:
        started = time.monotonic()
        assert not shutting_down(context, grace=0.1), "up for the whole grace: the error was real"
        assert time.monotonic() - started >= 0.1
        threading.Timer(0.05, lambda: rclpy.shutdown(context=context)).start()  # the signal thread's
        assert shutting_down(context, grace=2.0)
    finally:
        rclpy.try_shutdown(context=context)
