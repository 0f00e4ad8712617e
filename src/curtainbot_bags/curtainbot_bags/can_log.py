"""The hydraulics driver's CAN log (its `can_log_file`: .blf, .asc or candump .log, every
frame sent and received on all channels) and its command-to-feedback timing.

Frame IDs follow config/curtainbot.dbc (curtainbot_hydraulics.protocol): PC_Setpoint_<i>
= 0x200 + i from the PC, MC_Feedback_<i> = 0x300 + i from the motion controller, i the
cylinder's index in config/robot.yaml. For each set-point frame, the timing is the time
to the next feedback frame of the same cylinder: how old the newest answer to a command
is at the most. Timestamps are python-can's (the system clock), so they line up with the
bag's log times.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from curtainbot_bags.exceptions import BagsError
from curtainbot_hydraulics.protocol import FEEDBACK_BASE_ID, SETPOINT_BASE_ID

CAN_LOG_SUFFIXES = (".blf", ".asc", ".log")


@dataclass
class CanLog:
    path: Path
    timestamp: np.ndarray  # [s since the epoch] float64, sorted
    frame_id: np.ndarray  # int64 arbitration IDs
    channel: np.ndarray  # str channel names (as python-can reports them)

    def __len__(self) -> int:
        return len(self.timestamp)


def read_can_log(path: str | Path) -> CanLog:
    """Every frame of a python-can log (error frames left out), in time order."""
    import can  # python-can only here: the rest of the analysis does not need it

    path = Path(path)
    if path.suffix.lower() not in CAN_LOG_SUFFIXES:
        raise BagsError(f"{path}: unsupported CAN log format; expected one of {', '.join(CAN_LOG_SUFFIXES)}")
    options = {"relative_timestamp": False} if path.suffix.lower() == ".asc" else {}
    times, ids, channels = [], [], []
    try:
        with can.LogReader(str(path), **options) as reader:
            for message in reader:
                if message.is_error_frame:
                    continue
                times.append(message.timestamp)
                ids.append(message.arbitration_id)
                channels.append(str(message.channel))
    except (OSError, ValueError, EOFError, struct.error, zlib.error, can.CanError) as error:
        if not times:
            raise BagsError(f"{path}: cannot read the CAN log: {error}") from error
        # a log cut short (the driver killed): keep what was readable
    order = np.argsort(np.asarray(times, dtype=float), kind="stable")
    return CanLog(
        path,
        np.asarray(times, dtype=float)[order],
        np.asarray(ids, dtype=np.int64)[order],
        np.asarray(channels, dtype=object)[order],
    )


def find_can_log(bag_path: str | Path) -> Path | None:
    """The run's CAN log kept beside the bag: can.{blf,asc,log} in the bag directory or in
    its parent (the run directory), else None."""
    bag_path = Path(bag_path)
    directory = bag_path if bag_path.is_dir() else bag_path.parent
    for folder in (directory, directory.parent):
        for suffix in CAN_LOG_SUFFIXES:
            candidate = folder / f"can{suffix}"
            if candidate.is_file():
                return candidate
    return None


@dataclass
class CylinderTiming:
    setpoint_time: np.ndarray  # [s] every set-point frame of the cylinder
    latency: np.ndarray  # [s] to the next feedback frame (NaN: none came after it)
    setpoint_period: np.ndarray  # [s] between consecutive set-points
    feedback_period: np.ndarray  # [s] between consecutive feedback frames


def command_to_feedback(log: CanLog, cylinders: int) -> dict[int, CylinderTiming]:
    """Per cylinder index that has set-points in the log: set-point -> next feedback times."""
    timing = {}
    for index in range(cylinders):
        setpoints = log.timestamp[log.frame_id == SETPOINT_BASE_ID + index]
        if setpoints.size == 0:
            continue
        feedback = log.timestamp[log.frame_id == FEEDBACK_BASE_ID + index]
        following = np.searchsorted(feedback, setpoints, side="right")
        latency = np.full(setpoints.shape, np.nan)
        answered = following < feedback.size
        latency[answered] = feedback[following[answered]] - setpoints[answered]
        timing[index] = CylinderTiming(setpoints, latency, np.diff(setpoints), np.diff(feedback))
    return timing
