"""Pytest plugin loaded for every suite (pytest.ini `-p ros_fixtures`): DDS isolation and
a real rclpy context per test, one definition for all packages' tests."""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest


def pytest_configure(config: pytest.Config) -> None:
    # Every DDS participant of the run stays on loopback, in this run's own domain.
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ.setdefault("ROS_DOMAIN_ID", str(10 + os.getpid() % 90))


@pytest.fixture
def ros_context() -> Iterator[object]:
    """An initialized rclpy context of this test's own, shut down afterwards."""
    import rclpy
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        rclpy.shutdown(context=context)
