"""Message conversion between the driver core and ROS messages (the only module that builds them)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from sensor_msgs.msg import JointState

from curtainbot_hydraulics.cylinder_mapping import JointFeedback
from curtainbot_hydraulics.driver_core import DiagnosticEntry, HydraulicsDriverCore, StatusSnapshot
from curtainbot_hydraulics.faults import Fault
from curtainbot_hydraulics.gripper import GripperStatus
from curtainbot_msgs.msg import CylinderState, CylinderStates, DriverStatus, GripperState
from curtainbot_msgs.msg import Fault as FaultMsg


def to_joint_state(names: Sequence[str], feedback: JointFeedback, stamp) -> JointState:
    msg = JointState()
    msg.header.stamp = stamp
    msg.name = list(names)
    msg.position = feedback.position.tolist()
    msg.velocity = feedback.velocity.tolist()
    msg.effort = feedback.effort.tolist()
    return msg


class CylinderStatesMessage:
    """One CylinderStates message for the 30 cylinders, refilled on every `update`.

    Names and joints are set once; an update writes the numbers of the 30 entries in place
    (rclpy's publish serializes the message at once, so it can be refilled afterwards):
    a fraction of the cost of building 30 CylinderState messages every time.
    """

    def __init__(self, core: HydraulicsDriverCore) -> None:
        self.core = core
        self.retracted = core.mapping.cylinders.retracted_length
        self.msg = CylinderStates()
        self.msg.cylinders = [CylinderState(name=spec.name, joint=spec.joint) for spec in core.robot.cylinders]

    def update(self, force: np.ndarray, stamp) -> CylinderStates:
        core, monitor, msg = self.core, self.core.monitor, self.msg
        msg.header.stamp = stamp
        rows = zip(
            msg.cylinders,
            monitor.extension.tolist(),
            (monitor.extension + self.retracted).tolist(),
            monitor.velocity.tolist(),
            monitor.pressure_a.tolist(),
            monitor.pressure_b.tolist(),
            np.asarray(force, dtype=float).tolist(),
            (core.scheduler.extension + self.retracted).tolist(),
            monitor.axis_state.tolist(),
            monitor.fault_code.tolist(),
            strict=True,
        )
        for state, extension, length, velocity, p_a, p_b, f, setpoint, axis_state, fault_code in rows:
            state.extension = extension
            state.length = length
            state.velocity = velocity
            state.pressure_a = p_a
            state.pressure_b = p_b
            state.force = f
            state.length_setpoint = setpoint
            state.state = int(axis_state)
            state.fault_code = int(fault_code)
        return msg


def to_cylinder_states(core: HydraulicsDriverCore, force: np.ndarray, stamp) -> CylinderStates:
    """A new CylinderStates message (the node refills one CylinderStatesMessage instead)."""
    return CylinderStatesMessage(core).update(force, stamp)


def to_diagnostic_array(entries: Sequence[DiagnosticEntry], hardware_id: str, stamp) -> DiagnosticArray:
    msg = DiagnosticArray()
    msg.header.stamp = stamp
    for entry in entries:
        status = DiagnosticStatus()
        status.level = bytes((entry.level,))
        status.name = entry.name
        status.message = entry.message
        status.hardware_id = hardware_id
        status.values = [KeyValue(key=k, value=v) for k, v in entry.values.items()]
        msg.status.append(status)
    return msg


def _time(seconds: float) -> Time:
    """A builtin_interfaces/Time of `seconds` (the driver's steady clock; >= 0)."""
    nanoseconds = max(0, round(seconds * 1e9)) if math.isfinite(seconds) else 0
    return Time(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


def to_fault(fault: Fault) -> FaultMsg:
    return FaultMsg(kind=int(fault.kind), source=fault.source, detail=fault.detail, stamp=_time(fault.time))


def to_gripper_state(status: GripperStatus | None) -> GripperState:
    if status is None:
        return GripperState(feedback_age=math.inf)
    return GripperState(
        suction_commanded=status.suction_commanded,
        suction_on=status.suction_on,
        vacuum=float(status.vacuum),
        hold_threshold=float(status.hold_threshold),
        panel_present=status.panel_present,
        holding=status.holding,
        feedback_age=float(status.feedback_age),
    )


def to_driver_status(status: StatusSnapshot, stamp) -> DriverStatus:
    msg = DriverStatus()
    msg.header.stamp = stamp
    msg.state = int(status.state)
    msg.active = status.active
    msg.enable_required = status.enable_required
    msg.faults = [to_fault(f) for f in status.faults]
    msg.channels = list(status.channels)
    msg.controller_states = [int(s) for s in status.controller_states]
    msg.gripper = to_gripper_state(status.gripper)
    return msg
