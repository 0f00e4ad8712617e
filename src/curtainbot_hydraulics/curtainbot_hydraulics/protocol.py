"""The CAN protocol's constants: frame IDs, enumerations and fault codes.

The DBC (config/curtainbot.dbc) is the source of truth for the bit layout and scaling;
this module names the values the code branches on. The DBC generator writes these same
values into the file (VAL_ tables), and a test checks that they agree.

States follow CiA 408 (device profile for fluid power technology): an axis is INIT after
power-up, DISABLED with the valve in its fail-safe position, HOLD when it closes its
position loop on a *hold set-point* latched at entry (the PC's set-points are ignored),
ACTIVE when it follows the PC's set-points, FAULT_REACTION while it brings the axis to
rest after a fault, and FAULT (latched) until a fault reset moves it to DISABLED.
"""

from __future__ import annotations

from enum import IntEnum

# Frame IDs (11-bit). Lower ID wins arbitration: e-stop first, then faults, control,
# set-points, feedback, diagnostics and heartbeats.
ESTOP_ID = 0x010
EMCY_ID = 0x080
CONTROL_ID = 0x100
GRIPPER_COMMAND_ID = 0x110  # the vacuum gripper's valve, on the channel of the suction frame's cylinders
SETPOINT_BASE_ID = 0x200  # + global cylinder index 0..29
FEEDBACK_BASE_ID = 0x300  # + global cylinder index 0..29
GRIPPER_FEEDBACK_ID = 0x3E0
DIAG_ID = 0x3F0
HEARTBEAT_ID = 0x700

CONTROLLER_AXIS = 255  # EMCY "axis" of a fault of the controller itself

COUNTER_MODULO = 16  # 4-bit rolling counter on every frame


class AxisState(IntEnum):
    """CiA 408 device state of one axis (same values as curtainbot_msgs/CylinderState)."""

    INIT = 0
    DISABLED = 1
    HOLD = 2
    ACTIVE = 3
    FAULT_REACTION = 4
    FAULT = 5


class DeviceCommand(IntEnum):
    """The state the PC requests from the motion controller (PC_Control.command)."""

    DISABLE = 0
    HOLD = 1
    ACTIVE = 2


class SetpointMode(IntEnum):
    """How the motion controller uses PC_Setpoint.force (PC_Setpoint.mode)."""

    POSITION = 0  # position loop with velocity feed-forward; force ignored
    POSITION_FORCE_FF = 1  # plus a force (load-pressure) feed-forward
    POSITION_FORCE_LIMIT = 2  # plus pressure limiting: |force| <= the force field


class FaultCode(IntEnum):
    """Fault codes of MC_Emcy / MC_Diag (CiA 301 EMCY error-code classes)."""

    NONE = 0x0000
    GENERIC = 0x1000
    ESTOP = 0x1001
    SUPPLY_PRESSURE_LOW = 0x3100
    POSITION_SENSOR = 0x7320
    FOLLOWING_ERROR = 0x8611
    PC_HEARTBEAT_LOST = 0x8130
    SETPOINT_TIMEOUT = 0x8250
    SETPOINT_CHECKSUM = 0x8210
    VACUUM_LOW = 0x5300  # gripper: vacuum below the hold threshold with the suction on


class SuctionCommand(IntEnum):
    """The PC's command to the gripper's vacuum valve (PC_Gripper.suction)."""

    OFF = 0  # release: the cup vents (the controller obeys only in ACTIVE)
    ON = 1


def setpoint_frame_id(cylinder_index: int) -> int:
    return SETPOINT_BASE_ID + cylinder_index


def feedback_frame_id(cylinder_index: int) -> int:
    return FEEDBACK_BASE_ID + cylinder_index
