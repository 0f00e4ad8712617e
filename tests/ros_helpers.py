"""Helpers for tests that run real rclpy nodes: spin until a condition, fill messages."""

from __future__ import annotations

import importlib
import time
from collections.abc import Callable
from typing import Any

from rclpy.executors import SingleThreadedExecutor


def spin_until(executor: SingleThreadedExecutor, condition: Callable[[], bool], timeout: float) -> bool:
    """Spin `executor` until `condition()` holds or `timeout` [s] passes; return the condition."""
    deadline = time.monotonic() + timeout
    while not condition() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.02)
    return condition()


def _message_class(type_name: str) -> type:
    package, _, name = type_name.partition("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


def _value(field_type: str, seed: int) -> Any:
    """A deterministic non-default value of a rosidl field type string."""
    if field_type.startswith("sequence<"):
        inner = field_type[len("sequence<") : -1].split(",")[0]
        return [_value(inner, seed + k) for k in range(3)]
    if field_type.endswith("]"):
        inner, _, size = field_type[:-1].partition("[")
        return [_value(inner, seed + k) for k in range(int(size))]
    if field_type in ("double", "float"):
        return 0.25 * seed + 0.5
    if field_type == "boolean":
        return seed % 2 == 1
    if field_type in ("uint8", "uint16", "uint32", "uint64", "int8", "int16", "int32", "int64", "octet"):
        return seed % 100 + 1
    if field_type == "string":
        return f"value-{seed}"
    return filled_message(_message_class(field_type), seed)


def filled_message(message_class: type, seed: int = 1) -> Any:
    """An instance of `message_class` with every field set to a non-default value."""
    message = message_class()
    for k, (name, field_type) in enumerate(message_class.get_fields_and_field_types().items()):
        setattr(message, name, _value(field_type, seed + 7 * k))
    return message
