"""Joint states and link frames in Foxglove's well-known schemas, encoded by foxglove-sdk.

``foxglove.JointStates`` (one `JointState` per joint: position in rad, velocity in
rad/s, effort in N m) and ``foxglove.FrameTransforms`` (the robot's link frames) are
built with ``foxglove.messages`` and written as protobuf into the recorder's own
`mcap` Writer with the schema foxglove-sdk ships (a FileDescriptorSet named
``foxglove.JointStates`` / ``foxglove.FrameTransforms``). Protobuf, not JSON, because
rerun's MCAP reader decodes these schemas only in protobuf (JSON channels stay opaque
blobs there); Foxglove reads both.

Angles keep the RedBot conventions of the human-readable ``/<src>/joints`` channel
(hip from the downward vertical, positive forward; knee on the back of the leg, pi =
straight); only the unit changes: position = degrees / 180 * pi.

Link frames (Foxglove's z-up world, x forward, the sagittal plane at y = 0, as the
stick figure of `foxglove.stick_figure_scene`): ``world -> sagittal`` (identity, the
stick figure's frame), ``world -> hip`` (the hip height of `cpg.robot.pose`, the
treadmill view), and per leg ``hip -> <leg>_thigh`` (rotation by the hip angle about
y), ``<leg>_thigh -> <leg>_shin`` (the thigh's length down, rotation by the knee's
bend, pi - knee) and ``<leg>_shin -> <leg>_foot`` (the shin's length down). Each
link's -z axis points along it, from its joint to the next.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

#: What a joint-state topic holds: the angle asked of the servos or the angle they reached.
ROLES = ("commanded", "measured")
#: The role `Recorder.log_joint_angles` writes for each source: a plan commands, a body is measured.
DEFAULT_ROLE = {"sim": "commanded", "firmware": "commanded", "physics": "measured", "hardware": "measured"}
#: Joints whose angles give the link frames.
LEG_JOINTS = {"left": ("left_hip", "left_knee"), "right": ("right_hip", "right_knee")}
WORLD_FRAME = "world"
HIP_FRAME = "hip"
SCENE_FRAME = "sagittal"


def joint_states_topic(role: str) -> str:
    """The same topic in every recording (plan, firmware, physics, robot): ``/joints/<role>``."""
    return f"/joints/{role}"


TRANSFORMS_TOPIC = "/transforms"


def schema(message_cls):
    """(name, encoding, data) of a foxglove-sdk message class: the published schema, as the SDK ships it."""
    s = message_cls.get_schema()
    return s.name, s.encoding, bytes(s.data)


def _stamp(ns: int):
    from foxglove.messages import Timestamp

    return Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)


def joint_states_messages(abs_ns: np.ndarray, names: Sequence[str], position_rad: np.ndarray,
                          velocity_rad_s: np.ndarray | None = None, effort_nm: np.ndarray | None = None) -> list[bytes]:
    """One encoded foxglove.JointStates per sample; arrays (S, len(names)); absent quantities stay unset."""
    from foxglove.messages import JointState, JointStates

    out = []
    for k, ns in enumerate(abs_ns.tolist()):
        stamp = _stamp(ns)
        joints = []
        for i, name in enumerate(names):
            joints.append(JointState(
                name=name, position=float(position_rad[k, i]),
                velocity=None if velocity_rad_s is None else float(velocity_rad_s[k, i]),
                effort=None if effort_nm is None else float(effort_nm[k, i])))
        out.append(JointStates(timestamp=stamp, joints=joints).encode())
    return out


def _about_y(angle_rad: float):
    """The quaternion of a rotation by ``angle_rad`` about +y."""
    from foxglove.messages import Quaternion

    return Quaternion(x=0.0, y=float(np.sin(angle_rad / 2)), z=0.0, w=float(np.cos(angle_rad / 2)))


def link_frames(angles_deg: Mapping[str, np.ndarray], geometry=None) -> list[tuple[str, str, np.ndarray, np.ndarray]]:
    """(parent, child, translation (S, 3) m, rotation about y (S,) rad) per link, for legs with hip and knee given.

    The rotation is about y by minus the sagittal angle: a frame whose -z axis points at
    angle a from the downward vertical (forward positive) is the world's turned by -a
    about +y. The hip's height is `cpg.robot.pose`'s (the lower foot on the ground) when
    both legs are given, 0 otherwise.
    """
    from cpg.robot import Geometry, pose

    geo = geometry or Geometry()
    legs = [leg for leg, (hip, knee) in LEG_JOINTS.items() if hip in angles_deg and knee in angles_deg]
    if not legs:
        return []
    n = len(next(iter(angles_deg.values())))
    zero = np.zeros(n)
    if len(legs) == 2:
        hip_height = pose(*(angles_deg[j] for leg in LEG_JOINTS for j in LEG_JOINTS[leg]), geo).hip_height
    else:
        hip_height = zero
    frames = [(WORLD_FRAME, SCENE_FRAME, np.zeros((n, 3)), zero),
              (WORLD_FRAME, HIP_FRAME, np.stack([zero, zero, hip_height], axis=1), zero)]
    for leg in legs:
        hip_deg, knee_deg = (np.asarray(angles_deg[j], dtype=np.float64) for j in LEG_JOINTS[leg])
        down_thigh = np.tile([0.0, 0.0, -geo.thigh_m], (n, 1))
        down_shin = np.tile([0.0, 0.0, -geo.shin_m], (n, 1))
        frames += [(HIP_FRAME, f"{leg}_thigh", np.zeros((n, 3)), -np.radians(hip_deg)),
                   (f"{leg}_thigh", f"{leg}_shin", down_thigh, np.radians(180.0 - knee_deg)),
                   (f"{leg}_shin", f"{leg}_foot", down_shin, zero)]
    return frames


def frame_transforms_messages(abs_ns: np.ndarray, frames) -> list[bytes]:
    """One encoded foxglove.FrameTransforms per sample holding every link of `link_frames`."""
    from foxglove.messages import FrameTransform, FrameTransforms, Vector3

    out = []
    for k, ns in enumerate(abs_ns.tolist()):
        stamp = _stamp(ns)
        transforms = [FrameTransform(timestamp=stamp, parent_frame_id=parent, child_frame_id=child,
                                     translation=Vector3(x=float(tr[k, 0]), y=float(tr[k, 1]), z=float(tr[k, 2])),
                                     rotation=_about_y(float(rot[k])))
                      for parent, child, tr, rot in frames]
        out.append(FrameTransforms(transforms=transforms).encode())
    return out
