"""Bus load: the worst-case bounds against exact bit streams, and the default layout's margin."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from curtainbot_hydraulics.bus_layout import LAYOUT_NAMES, build_layout
from curtainbot_hydraulics.bus_load import (
    classic_frame_bits,
    classic_worst_case_bits,
    compute_bus_load,
    compute_channel_load,
    count_stuff_bits,
    crc15_can,
    fd_frame_bits,
    fd_worst_case_bits,
)
from curtainbot_hydraulics.codec import Codec
from curtainbot_hydraulics.driver_config import DriverConfig
from curtainbot_hydraulics.exceptions import HydraulicsConfigError
from curtainbot_model.config import RobotConfig


def _bits(data: bytes) -> list[int]:
    return [(byte >> (7 - k)) & 1 for byte in data for k in range(8)]


def test_crc15_check_value() -> None:
    assert crc15_can(_bits(b"123456789")) == 0x059E  # CRC-15/CAN catalogue check value


def test_stuffing_rule() -> None:
    assert count_stuff_bits([0] * 5) == 1
    assert count_stuff_bits([0] * 4 + [1] * 4) == 0
    # The stuff bit counts in the next run: 00000 (1) 111 is one run of four ones, 00000 (1) 1111 of five.
    assert count_stuff_bits([0] * 5 + [1] * 3) == 1
    assert count_stuff_bits([0] * 5 + [1] * 4) == 2
    assert count_stuff_bits([1, 0] * 20) == 0


def test_classic_worst_case_matches_the_literature() -> None:
    # Davis et al. 2007: 135 bits for 8 data bytes, 55 for none (standard IDs, with the 3-bit IFS).
    assert classic_worst_case_bits(8) == 135
    assert classic_worst_case_bits(0) == 55
    assert classic_frame_bits(0x7FF, bytes(8)) <= 135
    with pytest.raises(HydraulicsConfigError):
        classic_worst_case_bits(9)


@settings(max_examples=300, deadline=None)
@given(frame_id=st.integers(0, 0x7FF), data=st.binary(min_size=0, max_size=8))
def test_exact_classic_frames_never_exceed_the_bound(frame_id: int, data: bytes) -> None:
    exact = classic_frame_bits(frame_id, data)
    assert 47 + 8 * len(data) <= exact <= classic_worst_case_bits(len(data))


@settings(max_examples=200, deadline=None)
@given(frame_id=st.integers(0, 0x7FF), data=st.binary(min_size=0, max_size=64))
def test_exact_fd_frames_never_exceed_the_bound(frame_id: int, data: bytes) -> None:
    nominal, data_bits = fd_frame_bits(frame_id, data)
    worst_nominal, worst_data = fd_worst_case_bits(len(data))
    assert nominal <= worst_nominal and data_bits <= worst_data


def test_the_worst_case_is_nearly_attained(robot: RobotConfig) -> None:
    # A payload of runs of five equal bits stuffs about every fourth bit.
    worst = max(
        classic_frame_bits(frame_id, bytes([0x0F, 0x83, 0xE0, 0xF8, 0x3E, 0x0F, 0x83, 0xE0]))
        for frame_id in range(0, 0x800, 7)
    )
    assert worst >= classic_worst_case_bits(8) - 8


def _loads(codec: Codec, robot: RobotConfig, layout: str, rate: float = 200.0, **timing):
    return compute_bus_load(codec.database, build_layout(layout, robot.cylinder_names, **timing), rate, rate)


def test_default_layout_stays_under_70_percent_worst_case(codec: Codec, robot: RobotConfig) -> None:
    config = DriverConfig()
    loads = _loads(codec, robot, config.layout, config.setpoint_rate, bitrate=config.bitrate, fd=config.fd)
    assert [ld.channel for ld in loads] == ["legs_left", "legs_right", "arm"]
    for load in loads:
        assert load.worst_case_load <= 0.70, load
        assert 0.0 < load.typical_load < load.worst_case_load


def test_one_classic_bus_cannot_carry_the_robot(codec: Codec, robot: RobotConfig) -> None:
    (load,) = _loads(codec, robot, "single")
    # The estimate: one set-point and one feedback frame per cylinder at 200 Hz ~ 160 %.
    set_point_and_feedback = 30 * 2 * 200 * 135 / 1e6
    assert set_point_and_feedback == pytest.approx(1.62)
    assert load.worst_case_load > set_point_and_feedback  # plus heartbeats, diagnostics, EMCY, e-stop


def test_can_fd_brings_fewer_channels_under_the_limit(codec: Codec, robot: RobotConfig) -> None:
    assert all(ld.worst_case_load <= 0.70 for ld in _loads(codec, robot, "legs_arm", fd=True, data_bitrate=2_000_000))
    assert _loads(codec, robot, "legs_arm")[0].worst_case_load > 0.70  # classic: the legs channel does not fit
    (single,) = _loads(codec, robot, "single", fd=True, data_bitrate=5_000_000)
    assert single.worst_case_load < 0.70


def test_load_is_linear_in_the_cyclic_rates(codec: Codec, robot: RobotConfig) -> None:
    low = _loads(codec, robot, "legs_left_right_arm", 100.0)
    high = _loads(codec, robot, "legs_left_right_arm", 200.0)
    fixed = _loads(codec, robot, "legs_left_right_arm", 0.0)
    for lo, hi, base in zip(low, high, fixed):
        assert hi.worst_case_load - base.worst_case_load == pytest.approx(
            2 * (lo.worst_case_load - base.worst_case_load)
        )


def test_layouts_assign_every_cylinder_once(robot: RobotConfig) -> None:
    for name in LAYOUT_NAMES:
        layout = build_layout(name, robot.cylinder_names)
        indices = sorted(i for channel in layout.channels for i in channel.cylinder_indices)
        assert indices == list(range(30))
    with pytest.raises(HydraulicsConfigError, match="valid layouts"):
        build_layout("star", robot.cylinder_names)


def test_gripper_frames_count_on_the_manipulators_channel_only(codec: Codec, robot: RobotConfig) -> None:
    from curtainbot_hydraulics.bus_load import channel_messages
    from curtainbot_hydraulics.protocol import GRIPPER_COMMAND_ID, GRIPPER_FEEDBACK_ID

    gripper_ids = {GRIPPER_COMMAND_ID, GRIPPER_FEEDBACK_ID}
    for name, expected in (("legs_left_right_arm", "arm"), ("legs_arm", "arm"), ("single", "all")):
        layout = build_layout(name, robot.cylinder_names)
        loads = compute_bus_load(codec.database, layout, 200.0, 200.0)
        for channel, load in zip(layout.channels, loads):
            carries = channel.name == expected
            ids = {m.frame_id for m in channel_messages(codec.database, channel, carries)}
            assert (gripper_ids <= ids) == carries and (not gripper_ids & ids) == (not carries)
            assert load == compute_channel_load(codec.database, channel, 200.0, 200.0, carries_gripper=carries)
    # PC_Gripper every 20 ms and MC_Gripper every 10 ms: 150 frames/s more on the arm channel only.
    layout = build_layout("legs_left_right_arm", robot.cylinder_names)
    arm = layout.channels[2]
    with_gripper = compute_channel_load(codec.database, arm, 200.0, 200.0, carries_gripper=True)
    without_gripper = compute_channel_load(codec.database, arm, 200.0, 200.0, carries_gripper=False)
    assert with_gripper.frames_per_second - without_gripper.frames_per_second == pytest.approx(150.0)
    legs = compute_bus_load(codec.database, layout, 200.0, 200.0)[0]
    assert legs == compute_channel_load(codec.database, layout.channels[0], 200.0, 200.0, carries_gripper=False)
