"""The CAN database: generated from the robot config, complete, and able to carry every value."""

from __future__ import annotations

from curtainbot_hydraulics.can_database import build_messages, default_database_path, render_dbc
from curtainbot_hydraulics.codec import Codec
from curtainbot_hydraulics.protocol import (
    FEEDBACK_BASE_ID,
    SETPOINT_BASE_ID,
    AxisState,
    DeviceCommand,
    FaultCode,
    SetpointMode,
)
from curtainbot_model.config import RobotConfig


def test_committed_dbc_is_the_generated_one(robot: RobotConfig) -> None:
    assert default_database_path().read_text() == render_dbc(build_messages(robot.cylinder_names)), (
        "config/curtainbot.dbc is stale: generate_dbc config/robot.yaml -o config/curtainbot.dbc"
    )


def test_every_frame_has_counter_checksum_and_timing(codec: Codec) -> None:
    ids = [m.frame_id for m in codec.database.messages]
    assert len(ids) == len(set(ids)) == 7 + 2 * 30  # 5 machine frames, 2 gripper frames, 2 per cylinder
    for message in codec.database.messages:
        names = [s.name for s in message.signals]
        assert "counter" in names and names[-1] == "checksum", message.name
        assert message.frame_id < 0x800 and not message.is_extended_frame
        assert sum(s.length for s in message.signals) <= 8 * message.length
        attributes = message.dbc.attributes
        if attributes["GenMsgSendType"].value == 0:
            assert message.cycle_time > 0, message.name
        else:
            assert attributes["GenMsgDelayTime"].value > 0, message.name
        assert message.comment, message.name


def test_value_tables_match_the_protocol_enums(codec: Codec) -> None:
    feedback = codec.message("MC_Feedback_leg1_coxa_cyl").get_signal_by_name("axis_state")
    assert dict(feedback.choices) == {s.value: s.name for s in AxisState}
    command = codec.message("PC_Control").get_signal_by_name("command")
    assert dict(command.choices) == {c.value: c.name for c in DeviceCommand}
    mode = codec.message(f"PC_Setpoint_{'manip_3_q'}").get_signal_by_name("mode")
    assert dict(mode.choices) == {m.value: m.name for m in SetpointMode}
    emcy = codec.message("MC_Emcy").get_signal_by_name("fault_code")
    assert dict(emcy.choices) == {c.value: c.name for c in FaultCode}


def test_scaling_carries_every_cylinders_range(robot: RobotConfig, codec: Codec) -> None:
    for index, spec in enumerate(robot.cylinders):
        setpoint = codec.database.get_message_by_frame_id(SETPOINT_BASE_ID + index)
        feedback = codec.database.get_message_by_frame_id(FEEDBACK_BASE_ID + index)
        assert setpoint.name == f"PC_Setpoint_{spec.name}" and feedback.name == f"MC_Feedback_{spec.name}"
        for message in (setpoint, feedback):
            position = message.get_signal_by_name("position")
            assert position.minimum <= 0.0 and position.maximum >= spec.stroke
            assert position.scale <= 1e-5  # 10 um
            velocity = message.get_signal_by_name("velocity")
            assert velocity.minimum <= -spec.max_velocity and velocity.maximum >= spec.max_velocity
        force = setpoint.get_signal_by_name("force")
        assert force.minimum <= -spec.max_pull_force and force.maximum >= spec.max_push_force
        for chamber in ("pressure_a", "pressure_b"):
            pressure = feedback.get_signal_by_name(chamber)
            assert pressure.minimum <= 0.0 and pressure.maximum >= 1.05 * spec.supply_pressure  # relief
            assert pressure.unit == "Pa"
