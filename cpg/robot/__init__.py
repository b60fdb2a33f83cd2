"""The RedBot: geometry and kinematics, its servos, and the thesis' torque analysis (docs/model.md#the-redbot).

`cpg.robot.kinematics` turns joint angles into positions (the treadmill view);
`cpg.robot.servos` reads table01; `cpg.robot.torques` is the glued-foot torque model.
The contact simulation lives in `cpg.physics`.
"""

from .kinematics import Geometry, Leg, Pose, load_geometry, pose
from .servos import JOINTS, Servo, load_servos
from .torques import (
    GRAVITY_M_S2,
    JointTorques,
    TorqueAnalysis,
    analyse_torques,
    five_point_derivative,
    second_difference,
    servo_margins,
    static_torques,
)

__all__ = [
    "Geometry", "Leg", "Pose", "load_geometry", "pose",
    "JOINTS", "Servo", "load_servos",
    "GRAVITY_M_S2", "JointTorques", "TorqueAnalysis", "analyse_torques", "five_point_derivative",
    "second_difference", "servo_margins", "static_torques",
]
