"""Independent references shared by the WBC tests (importable: on pytest.ini's pythonpath)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def contact_point_model(dynamics, q: np.ndarray) -> tuple[pin.Model, pin.Data, list[int]]:
    """A copy of the robot's model with one frame fixed in each tibia at the material point of
    its foot sphere that touches flat ground at `q` (one radius below the centre): Pinocchio's
    own Jacobians of those frames are the independent reference for the WBC's contact rows."""
    model = dynamics.model.copy()
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    frames = []
    for leg, frame in enumerate(dynamics.foot_frames):
        foot = model.frames[frame]
        offset = data.oMf[frame].rotation.T @ np.array([0.0, 0.0, -dynamics.robot.legs[leg].foot_radius])
        placement = foot.placement * pin.SE3(np.eye(3), offset)
        frames.append(model.addFrame(pin.Frame(f"contact_{leg}", foot.parentJoint, placement, pin.FrameType.OP_FRAME)))
    return model, model.createData(), frames
