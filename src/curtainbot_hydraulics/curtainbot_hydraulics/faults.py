"""Typed faults of the hydraulics driver: a kind, a source and a detail for people.

`FaultKind` has the values of curtainbot_msgs/msg/Fault.msg's KIND_* constants (a test
checks that they agree). The driver latches at most one fault per (kind, source): the
detail (values, elapsed times) and the time are never part of the key, so a lasting cause
latches once and logs once.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

DRIVER_SOURCE = "driver"
GRIPPER_SOURCE = "gripper"


class FaultKind(IntEnum):
    BOOT_TIMEOUT = 1  # no controller heartbeat within boot_timeout (source: channel)
    HEARTBEAT_LOST = 2  # controller heartbeat older than heartbeat_timeout (source: channel)
    HEARTBEAT_STALE = 3  # controller heartbeat counter stuck (source: channel)
    FEEDBACK_MISSING = 4  # a cylinder's feedback older than feedback_timeout (source: cylinder)
    FEEDBACK_STALE = 5  # a cylinder's feedback counter stuck (source: cylinder)
    CHECKSUM = 6  # checksum errors beyond max_checksum_errors (source: channel)
    EMCY = 7  # an EMCY frame from the controller (source: cylinder or channel)
    AXIS_FAULT = 8  # an axis reports the CiA 408 FAULT state (source: channel)
    ENABLE_TIMEOUT = 9  # axes did not reach HOLD within enable_timeout (source: driver)
    BUS_ERROR = 10  # send failure, bus-off or a dead receive thread (source: channel)
    ESTOP = 11  # an e-stop request (source: who asked)
    VACUUM_LOST = 12  # vacuum below the hold threshold with the suction on (source: gripper)
    GRIPPER_FEEDBACK = 13  # gripper feedback missing or stale (source: gripper)


@dataclass(frozen=True)
class Fault:
    kind: FaultKind
    source: str
    detail: str = ""
    time: float = 0.0  # [s] when it latched, on the driver's steady clock

    @property
    def key(self) -> tuple[FaultKind, str]:
        return (self.kind, self.source)

    def describe(self) -> str:
        return f"{self.kind.name} {self.source}: {self.detail}" if self.detail else f"{self.kind.name} {self.source}"
