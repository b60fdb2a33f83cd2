"""The Canonical rules' GIF poses (cpg.protocols.canonical.played_pose): each leg's joints are taken
from the controller's own column order, whatever it is, and cut to the requested ticks."""

from types import SimpleNamespace

import numpy as np

from cpg.protocols.canonical import played_pose
from cpg.robot.kinematics import Geometry, pose


def test_columns_are_picked_by_joint_name_and_cut_to_n_ticks():
    ticks = np.arange(6, dtype=float)
    columns = {"right_knee": 120 + ticks, "left_hip": -10 + ticks, "right_hip": 5 - ticks, "left_knee": 150 - ticks}
    order = list(columns)  # not the application's order
    played = SimpleNamespace(commands_deg=np.stack([columns[j] for j in order], axis=1))
    got = played_pose(played, order, Geometry(), 4)
    want = pose(columns["left_hip"][:4], columns["left_knee"][:4], columns["right_hip"][:4], columns["right_knee"][:4], Geometry())
    for leg in ("left", "right"):
        for point in ("hip", "knee", "foot"):
            np.testing.assert_array_equal(getattr(getattr(got, leg), point), getattr(getattr(want, leg), point))
    np.testing.assert_array_equal(got.left_stance, want.left_stance)
    assert played_pose(played, order, Geometry()).left.foot.shape == (6, 2)
