"""One angle -> pulse mapping (issue 25 item 3): the firmware export's placeholder calibration, the serial link's
pulse_to_deg and docs/protocol.md ("Pulse: 1500 us + 10 us/deg x (commanded - neutral)") agree."""

from __future__ import annotations

import pytest

from cpg.errors import UserError
from cpg.firmware.export import ServoCalibration
from cpg.hardware.protocol import pulse_to_deg
from cpg.model.controller import load_controller
from cpg.robot.servos import JOINTS, nominal_pulse_us

HUMAN = "tests/data/firmware/human_combined_controller.yaml"


def test_the_export_places_1500_us_at_the_neutral_angle_like_the_link():
    ctl = load_controller(HUMAN)
    cal = ServoCalibration()
    for joint in ctl.joints:
        (lo, p_lo), (hi, p_hi) = cal.points(joint)
        neutral = {"hip": 0.0, "knee": 135.0}[joint.name.split("_")[1]]  # docs/protocol.md, "Angles"
        assert (lo, hi) == tuple(joint.limits_deg)
        assert p_lo == round(1500 + 10 * (lo - neutral)) and p_hi == round(1500 + 10 * (hi - neutral))
        for a, p in ((lo, p_lo), (hi, p_hi)):  # the link reads the export's pulse back as the angle (within rounding)
            assert pulse_to_deg(p, JOINTS.index(joint.name)) == pytest.approx(a, abs=0.05)


def test_the_knee_example():
    """Worked by hand: a knee at 180 deg (straight) is 45 deg above its 135 deg neutral: 1500 + 450 us."""
    assert nominal_pulse_us(180.0, "left_knee") == 1950.0
    assert nominal_pulse_us(-45.0, "right_hip") == 1050.0


def test_a_joint_that_is_not_a_redbot_joint_is_refused():
    with pytest.raises(UserError, match="'elbow' is not a RedBot joint"):
        nominal_pulse_us(0.0, "elbow")
