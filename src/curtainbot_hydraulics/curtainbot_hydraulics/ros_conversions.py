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
        core, msg = self.core, self.msg
        msg.header.stamp = stamp
        rows = zip(
            msg.cylinders,
            core.extension.tolist(),
            (core.extension + self.retracted).tolist(),
            core.velocity.tolist(),
            core.pressure_a.tolist(),
            core.pressure_b.tolist(),
            np.asarray(force, dtype=float).tolist(),
            (core.setpoint_extension + self.retracted).tolist(),
            core.axis_state.tolist(),
            core.fault_code.tolist(),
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
