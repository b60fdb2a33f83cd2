"""The hardware side's constants against independent numbers: table01's servo speeds typed in as
printed, the virtual servo's step response, the calibration file read back, the int16 table guard.

The C servo model equals the Python one (tests/test_hardware_virtual.py); both take their slew
constants from `ServoSettings`, so only a check against numbers that do not come from that code can
catch a wrong constant. These are typed from data/thesis/table01_servos.csv (Table 1): 60 deg in
0.10 s (S9402, hips) and 0.09 s (S9602, knees) at 6 V; 0.13 s and 0.11 s at 4.8 V.
"""

import numpy as np
import pytest
import yaml

from cpg.errors import UserError
from cpg.hardware import protocol as p
from cpg.hardware.calibrate import SweepSettings, load_calibration, write_calibration
from cpg.hardware.plan import Plan
from cpg.hardware.servo_model import simulate_adc
from cpg.hardware.virtual import ServoSettings

HIP_6V, KNEE_6V = 60 / 0.10, 60 / 0.09  # deg/s, Table 1
HIP_4V8, KNEE_4V8 = 60 / 0.13, 60 / 0.11


def test_slew_rates_are_table01s_printed_speeds():
    assert p.JOINTS == ("left_hip", "left_knee", "right_hip", "right_knee")
    assert ServoSettings().slew_deg_per_s() == pytest.approx([HIP_6V, KNEE_6V, HIP_6V, KNEE_6V], rel=1e-12)
    assert ServoSettings(supply_v=4.8).slew_deg_per_s() == pytest.approx([HIP_4V8, KNEE_4V8, HIP_4V8, KNEE_4V8], rel=1e-12)
    # per 1 ms sub-step in Q16.16 degrees: 0.6 deg (hip) and 0.667 deg (knee)
    assert ServoSettings().constants()["slew_step_q16"] == [39322, 43691, 39322, 43691]


def _pulse(joint: int, deg: float) -> int:
    return p.PULSE_CENTRE_US + round((deg - p.NEUTRAL_DEG[joint]) * p.PULSE_US_PER_DEG)


def test_virtual_servo_step_moves_at_table01_speed_then_lags():
    """From the straight-leg home pose, a 60 deg step on every joint.

    A first-order lag of 30 ms asks for (error / 30 ms); the servo can give at most its no-load
    speed, so while the error exceeds speed x 30 ms (18 deg hips, 20 deg knees) each 20 ms tick moves
    exactly speed x 20 ms: 12 deg (hips), 13.3 deg (knees), for the first three ticks. One ADC count is
    270/1023 = 0.26 deg; a reading rounds to half a count, so a difference is good to one count.
    """
    settings = ServoSettings(lag_s=0.03)
    goal = [60.0, 120.0, -60.0, 120.0]  # hips forward / back, knees bent by 60 deg
    pulses = np.tile([_pulse(j, goal[j]) for j in range(4)], (40, 1))
    adc = simulate_adc(pulses, settings.constants())
    deg = np.stack([p.adc_to_deg(adc[:, j].astype(float), j) for j in range(4)], axis=1)
    count = p.ADC_SPAN_DEG / p.ADC_MAX
    speed = np.array([HIP_6V, KNEE_6V, HIP_6V, KNEE_6V])
    direction = np.sign(np.array(goal) - np.array(p.HOME_DEG))
    np.testing.assert_allclose(deg[0], p.HOME_DEG, atol=count)
    for k in (1, 2, 3):
        moved = (deg[k] - deg[0]) * direction
        np.testing.assert_allclose(moved, speed * 0.02 * k, atol=count, err_msg=f"tick {k}")
    # then the lag: the remaining error shrinks by (1 - 1 ms / 30 ms)^20 = 0.508 per tick
    error = np.abs(deg - np.array(goal))
    assert (error[4] < speed * 0.03).all()  # within speed x lag from tick 4 on: the lag alone moves it
    ratio = error[5:7] / error[4:6]
    np.testing.assert_allclose(ratio, (1 - 1 / 30) ** 20, atol=0.03)  # 3-13 deg of error, one count each
    np.testing.assert_allclose(deg[-1], goal, atol=count)


def test_calibration_file_round_trip(tmp_path):
    joints = {"left_hip": {"gain": 1.0125, "offset_deg": -2.5}, "left_knee": {"gain": 0.98, "offset_deg": 3.25},
              "right_hip": {"gain": 1.5, "offset_deg": 0.0}, "right_knee": {"gain": 0.75, "offset_deg": -89.5}}
    before = {j: 4.0 for j in joints}
    write_calibration(tmp_path / "calibration.yaml", joints, before, None, SweepSettings())
    back = load_calibration(tmp_path / "calibration.yaml")
    for j, v in joints.items():
        assert back[j]["gain"] == v["gain"] and back[j]["offset_deg"] == v["offset_deg"], j
    doc = yaml.safe_load((tmp_path / "calibration.yaml").read_text())
    assert doc["error_before_deg"] == before and doc["error_after_deg"] is None
    # the firmware's copy: gain in Q16.16, offset in centidegrees, in the protocol's joint order
    header = (tmp_path / "calibration.h").read_text()
    assert "#define CAL_GAIN_Q16 {66355, 64225, 98304, 49152}" in header  # 1.0125 * 65536 = 66355.2, ...
    assert "#define CAL_OFFSET_CDEG {-250, 325, 0, -8950}" in header


@pytest.mark.parametrize("deg,fits", [(327.67, True), (-327.67, True), (327.675, False), (-327.68, False), (400.0, False)])
def test_table_angles_int16_guard_at_and_past_its_limit(deg, fits):
    """A SAMPLE/TABLE angle is int16 centidegrees: +-327.67 deg is the last that fits."""
    angles = np.array([[0.0, 180.0, 0.0, 180.0], [deg, 150.0, -deg, 150.0]])
    plan = Plan("table", "t.csv", angles, cyclic=True)
    if fits:
        cdeg = plan.table_cdeg()
        assert cdeg.dtype == np.int16 and cdeg[1, 0] == round(deg * 100) and cdeg[1, 2] == -round(deg * 100)
    else:
        with pytest.raises(UserError, match=r"t.csv: table angles must lie within \+-327 deg"):
            plan.table_cdeg()
