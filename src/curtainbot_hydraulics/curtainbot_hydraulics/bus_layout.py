"""Which cylinders' frames travel on which CAN channel, at which bitrate, classic or FD.

Every channel has its own motion controller and carries the common frames (e-stop,
control/heartbeat both ways, EMCY, diagnostics) plus one set-point and one feedback frame
per cylinder assigned to it. Named layouts:

- ``legs_left_right_arm`` (default): three channels, legs 2-3-4 (left), legs 1-5-6
  (right), the folding arm and the manipulator (12 cylinders). Each stays under 70 %
  worst-case load on classic CAN at 1 Mbit/s and 200 Hz.
- ``legs_arm``: two channels, all legs / arm and manipulator; needs CAN FD.
- ``single``: one channel for all 30 cylinders; only CAN FD with a fast data phase fits.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from curtainbot_hydraulics.exceptions import HydraulicsConfigError

LAYOUT_NAMES = ("legs_left_right_arm", "legs_arm", "single")
LEFT_LEGS = ("leg2", "leg3", "leg4")  # leg 1 front-right, counter-clockwise from above
RIGHT_LEGS = ("leg1", "leg5", "leg6")
MANIPULATOR_PREFIX = "manip_"  # the manipulator's cylinders; the vacuum gripper's frames share their channel


@dataclass(frozen=True)
class ChannelSpec:
    """One CAN channel: its name, the cylinders on it (global indices) and its bit timing."""

    name: str
    cylinder_indices: tuple[int, ...]
    bitrate: int  # [bit/s] nominal (arbitration) bitrate
    fd: bool = False
    data_bitrate: int = 0  # [bit/s] CAN FD data phase (with bit-rate switch); 0: same as bitrate

    @property
    def effective_data_bitrate(self) -> int:
        return self.data_bitrate if self.fd and self.data_bitrate > 0 else self.bitrate


@dataclass(frozen=True)
class BusLayout:
    name: str
    channels: tuple[ChannelSpec, ...]

    def channel_of(self, cylinder_index: int) -> int:
        for k, channel in enumerate(self.channels):
            if cylinder_index in channel.cylinder_indices:
                return k
        raise HydraulicsConfigError(f"cylinder {cylinder_index} is on no channel of layout {self.name}")


def build_layout(
    name: str,
    cylinder_names: Sequence[str],
    bitrate: int = 1_000_000,
    fd: bool = False,
    data_bitrate: int = 0,
) -> BusLayout:
    """The named layout for these cylinders (names as in config/robot.yaml)."""
    if bitrate <= 0 or data_bitrate < 0 or (fd and data_bitrate and data_bitrate < bitrate):
        raise HydraulicsConfigError(f"invalid bit timing: bitrate {bitrate}, data_bitrate {data_bitrate}")

    def indices(predicate) -> tuple[int, ...]:
        return tuple(i for i, n in enumerate(cylinder_names) if predicate(n))

    def is_leg(n: str, legs: Sequence[str]) -> bool:
        return any(n.startswith(f"{leg}_") for leg in legs)

    all_legs = LEFT_LEGS + RIGHT_LEGS
    if name == "legs_left_right_arm":
        groups = [
            ("legs_left", indices(lambda n: is_leg(n, LEFT_LEGS))),
            ("legs_right", indices(lambda n: is_leg(n, RIGHT_LEGS))),
            ("arm", indices(lambda n: not is_leg(n, all_legs))),
        ]
    elif name == "legs_arm":
        groups = [("legs", indices(lambda n: is_leg(n, all_legs))), ("arm", indices(lambda n: not is_leg(n, all_legs)))]
    elif name == "single":
        groups = [("all", tuple(range(len(cylinder_names))))]
    else:
        raise HydraulicsConfigError(f"unknown bus layout {name!r}; valid layouts: {', '.join(LAYOUT_NAMES)}")
    assigned = sorted(i for _, group in groups for i in group)
    if assigned != list(range(len(cylinder_names))):
        raise HydraulicsConfigError(f"layout {name} does not assign every cylinder exactly once")
    return BusLayout(
        name, tuple(ChannelSpec(channel, group, bitrate, fd, data_bitrate if fd else 0) for channel, group in groups)
    )


def gripper_channel(layout: BusLayout, cylinder_names: Sequence[str]) -> int | None:
    """The channel of the manipulator's cylinders, which carries the gripper's frames (None without them)."""
    for k, channel in enumerate(layout.channels):
        if any(cylinder_names[i].startswith(MANIPULATOR_PREFIX) for i in channel.cylinder_indices):
            return k
    return None
