"""Message conversion between the driver core and ROS messages (the only module that builds them)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from sensor_msgs.msg import JointState

from curtainbot_hydraulics.cylinder_mapping import JointFeedback
from curtainbot_hydraulics.driver_core import DiagnosticEntry, HydraulicsDriverCore
from curtainbot_msgs.msg import CylinderState, CylinderStates


def to_joint_state(names: Sequence[str], feedback: JointFeedback, stamp) -> JointState:
    msg = JointState()
    msg.header.stamp = stamp
    msg.name = list(names)
    msg.position = feedback.position.tolist()
    msg.velocity = feedback.velocity.tolist()
    msg.effort = feedback.effort.tolist()
    return msg


def to_cylinder_states(core: HydraulicsDriverCore, force: np.ndarray, stamp) -> CylinderStates:
    msg = CylinderStates()
    msg.header.stamp = stamp
    retracted = core.mapping.cylinders.retracted_length
    for i, spec in enumerate(core.robot.cylinders):
        state = CylinderState()
        state.name = spec.name
        state.joint = spec.joint
        state.extension = float(core.extension[i])
        state.length = float(core.extension[i] + retracted[i])
        state.velocity = float(core.velocity[i])
        state.pressure_a = float(core.pressure_a[i])
        state.pressure_b = float(core.pressure_b[i])
        state.force = float(force[i])
        state.length_setpoint = float(core.setpoint_extension[i] + retracted[i])
        state.state = int(core.axis_state[i])
        state.fault_code = int(core.fault_code[i])
        msg.cylinders.append(state)
    return msg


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
