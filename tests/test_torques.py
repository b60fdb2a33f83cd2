"""The thesis' glued-foot torque analysis (cpg.robot.torques) against hand-computed cases."""

from pathlib import Path

import numpy as np
import pytest

from cpg.errors import UserError
from cpg.robot import (
    GRAVITY_M_S2 as G,
    Geometry,
    analyse_torques,
    five_point_derivative,
    load_geometry,
    load_servos,
    second_difference,
    servo_margins,
    static_torques,
)

ROOT = Path(__file__).resolve().parents[1]
GEO = load_geometry(ROOT / "data" / "thesis" / "redbot_geometry.csv")
SERVOS = load_servos(ROOT / "data" / "thesis" / "table01_servos.csv")


def test_servos_at_6v_from_table01():
    hip, knee = SERVOS["left_hip"], SERVOS["right_knee"]
    assert hip.model == "Futaba S9402" and knee.model == "Futaba S9602"
    assert hip.max_torque_nm == pytest.approx(0.785) and knee.max_torque_nm == pytest.approx(0.265)
    # 60 deg in 0.10 s and 0.09 s
    assert hip.max_speed_rad_s == pytest.approx(np.pi / 3 / 0.10)
    assert knee.max_speed_rad_s == pytest.approx(np.pi / 3 / 0.09)
    assert load_servos(ROOT / "data" / "thesis" / "table01_servos.csv", 4.8)["left_hip"].max_torque_nm == pytest.approx(0.628)
    with pytest.raises(UserError, match="not 5"):
        load_servos(ROOT / "data" / "thesis" / "table01_servos.csv", 5.0)


def one_pose(lh, lk, rh, rk):
    return {"left_hip": [lh], "left_knee": [lk], "right_hip": [rh], "right_knee": [rk]}


def test_swing_leg_gravity_torques_by_hand():
    # left leg straight and vertical (stance), right leg: thigh 30 deg forward, knee 140 deg
    s = static_torques(one_pose(0.0, 180.0, 30.0, 140.0), GEO)
    a, shin = np.radians(30.0), np.radians(30.0 - 40.0)
    thigh_x = 0.0175 * np.sin(a)
    knee_x, knee_y = 0.1 * np.sin(a), -0.1 * np.cos(a)
    shin_x, shin_y = knee_x + 0.02 * np.sin(shin), knee_y - 0.02 * np.cos(shin)
    # the leg is forward: gravity pulls the hip back (negative), so the motor must push forward
    hip_by_hand = -G * (0.055 * thigh_x + 0.031 * shin_x)
    knee_by_hand = -G * 0.031 * (shin_x - knee_x)
    tau, inertia, stance = s["right_hip"]
    assert not stance[0]
    assert tau[0] == pytest.approx(hip_by_hand, rel=1e-12)
    assert inertia[0] == pytest.approx(0.055 * 0.0175**2 + 0.031 * (shin_x**2 + shin_y**2), rel=1e-12)
    tau_k, inertia_k, _ = s["right_knee"]
    assert tau_k[0] == pytest.approx(knee_by_hand, rel=1e-12)  # shin 10 deg back: knee_by_hand > 0
    assert knee_by_hand > 0
    assert inertia_k[0] == pytest.approx(0.031 * 0.02**2, rel=1e-12)


def test_stance_leg_carries_the_body_above_it():
    # stance knee (left, straight and vertical) carries hip mass (above it: no arm), its thigh
    # mass (no arm) and the swing leg (arm = its masses' x offsets); clockwise as it straightens
    s = static_torques(one_pose(0.0, 180.0, 30.0, 140.0), GEO)
    swing_hip = s["right_hip"][0][0]
    tau, inertia, stance = s["left_knee"]
    assert stance[0]
    assert tau[0] == pytest.approx(-swing_hip, rel=1e-12)  # same masses, same arms, opposite rotation
    tau_h, _, _ = s["left_hip"]
    assert tau_h[0] == pytest.approx(-swing_hip, rel=1e-12)
    # straight legs under the hips: no torque anywhere
    still = static_torques(one_pose(0.0, 180.0, 0.0, 180.0), GEO)
    for tau, _, _ in still.values():
        assert tau[0] == pytest.approx(0.0, abs=1e-15)


def test_difference_formulas_exact_on_polynomials():
    dt = 0.02
    t = np.arange(20) * dt
    theta = 0.3 + 1.5 * t - 4.0 * t**2 + 2.0 * t**3  # the 5-point stencil is exact up to degree 4
    omega = five_point_derivative(theta, dt)
    alpha = second_difference(theta, dt)
    np.testing.assert_allclose(omega[2:-2], (1.5 - 8.0 * t + 6.0 * t**2)[2:-2], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(alpha[1:-1], (-8.0 + 12.0 * t)[1:-1], rtol=1e-9, atol=1e-9)
    assert np.isnan(omega[[0, 1, -2, -1]]).all() and np.isnan(alpha[[0, -1]]).all()


def test_periodic_differences_on_a_sine():
    n, f = 50, 1.0
    dt = 1 / f / n
    t = np.arange(n) * dt
    w = 2 * np.pi * f
    omega = five_point_derivative(np.sin(w * t), dt, periodic=True)
    alpha = second_difference(np.sin(w * t), dt, periodic=True)
    np.testing.assert_allclose(omega, w * np.cos(w * t), atol=2e-4 * w)
    np.testing.assert_allclose(alpha, -w**2 * np.sin(w * t), atol=3e-3 * w**2)


def test_motor_torque_is_net_minus_gravity_for_a_swinging_knee():
    # swing knee under constant angular acceleration; left leg stands straight
    dt, alpha = 0.02, 5.0
    t = np.arange(12) * dt
    knee = 150.0 + np.degrees(0.5 * alpha * t**2)
    angles = {"left_hip": np.zeros_like(t), "left_knee": np.full_like(t, 180.0),
              "right_hip": np.full_like(t, 20.0), "right_knee": knee}
    res = analyse_torques(angles, dt, GEO)
    jt = res.joints["right_knee"]
    inertia = 0.031 * 0.02**2
    np.testing.assert_allclose(jt.alpha_rad_s2[1:-1], alpha, rtol=1e-9)
    np.testing.assert_allclose(jt.net_nm[1:-1], inertia * alpha, rtol=1e-9)
    shin = np.radians(20.0 - (180.0 - knee))
    gravity = -G * 0.031 * 0.02 * np.sin(shin)
    np.testing.assert_allclose(jt.gravity_nm, gravity, rtol=1e-9)
    np.testing.assert_allclose(jt.motor_nm[1:-1], (inertia * alpha - gravity)[1:-1], rtol=1e-9)
    np.testing.assert_allclose(jt.omega_rad_s[2:-2], alpha * t[2:-2], rtol=1e-9)


def test_servo_margins_fractions_and_exceedance():
    dt = 0.02
    t = np.arange(100) * dt
    # a fast hip swing: 40 deg amplitude at 3 Hz -> peak speed 2 pi 3 * 0.698 = 13.2 rad/s > 10.47
    hip = 40.0 * np.sin(2 * np.pi * 3 * t)
    angles = {"left_hip": hip, "left_knee": np.full_like(t, 180.0), "right_hip": -hip, "right_knee": np.full_like(t, 180.0)}
    res = analyse_torques(angles, dt, GEO)
    margins = servo_margins(res, SERVOS, period_s=1 / 3, window=slice(2, -2))
    row = margins["left_hip"]
    peak = np.nanmax(np.abs(res.joints["left_hip"].omega_rad_s[2:-2]))
    assert row["peak_speed_rad_s"] == pytest.approx(peak)
    assert row["speed_fraction"] == pytest.approx(peak / (np.pi / 3 / 0.10))
    assert row["speed_fraction"] > 1 and 0 < row["speed_exceeded_pct"] < 100
    assert margins["left_knee"]["speed_fraction"] == 0.0
    assert 0 <= row["speed_peak_phase"] < 1


def test_bad_input():
    with pytest.raises(UserError, match="no angles"):
        analyse_torques({"left_hip": [0.0] * 5}, 0.02, Geometry())
    with pytest.raises(UserError, match="at least 5"):
        analyse_torques({j: [0.0] * 3 for j in ("left_hip", "left_knee", "right_hip", "right_knee")}, 0.02)
    with pytest.raises(UserError, match="positive"):
        analyse_torques({j: [0.0] * 9 for j in ("left_hip", "left_knee", "right_hip", "right_knee")}, 0.0)


def test_tilted_stance_leg_by_hand():
    """Stance leg not vertical (left: hip 20 deg, knee 160 deg), swing leg back (right: hip -15, knee 120).

    Positions from trigonometry alone (hip at x = 0): thigh direction at the hip angle, shin at
    hip - (180 - knee); each leg's point masses l2 along the thigh and l3 along the shin.
    """
    s = static_torques(one_pose(20.0, 160.0, -15.0, 120.0), GEO)
    l1, l2, l3 = 0.100, 0.0175, 0.020
    m_hip, m_thigh, m_shin = 0.100, 0.055, 0.031
    sin = lambda deg: np.sin(np.radians(deg))  # noqa: E731
    cos = lambda deg: np.cos(np.radians(deg))  # noqa: E731
    # the left foot is lower, so it is the stance foot
    assert l1 * cos(20) + l1 * cos(20 - 20) > l1 * cos(-15) + l1 * cos(-15 - 60)
    knee_x, knee_y = l1 * sin(20), -l1 * cos(20)  # the stance knee, from the hip
    own_thigh_x, own_thigh_y = l2 * sin(20), -l2 * cos(20)
    other_thigh_x, other_thigh_y = l2 * sin(-15), -l2 * cos(-15)
    other_shin_x, other_shin_y = l1 * sin(-15) + l3 * sin(-75), -l1 * cos(-15) - l3 * cos(-75)
    above_knee = [(m_thigh, own_thigh_x, own_thigh_y), (m_hip, 0.0, 0.0),
                  (m_thigh, other_thigh_x, other_thigh_y), (m_shin, other_shin_x, other_shin_y)]
    # stance knee: straightening turns everything above it clockwise (s = -1): tau = +g sum m (x - x_knee)
    knee_by_hand = G * sum(m * (x - knee_x) for m, x, _ in above_knee)
    knee_inertia = sum(m * ((x - knee_x) ** 2 + (y - knee_y) ** 2) for m, x, y in above_knee)
    tau, inertia, stance = s["left_knee"]
    assert stance[0]
    assert tau[0] == pytest.approx(knee_by_hand, rel=1e-12)
    assert inertia[0] == pytest.approx(knee_inertia, rel=1e-12)
    # the stance knee's own thigh mass is 16 % of it: leaving it out cannot hide in the tolerance
    own_share = G * m_thigh * (own_thigh_x - knee_x)
    assert abs(own_share) > 0.1 * abs(knee_by_hand)
    # stance hip: the hip/pole mass (no arm) and the other leg
    hip_by_hand = G * (m_thigh * other_thigh_x + m_shin * other_shin_x)
    tau_h, inertia_h, stance_h = s["left_hip"]
    assert stance_h[0]
    assert tau_h[0] == pytest.approx(hip_by_hand, rel=1e-12)
    assert inertia_h[0] == pytest.approx(m_thigh * l2**2 + m_shin * (other_shin_x**2 + other_shin_y**2), rel=1e-12)
    # held still: no acceleration, so the motor only holds against gravity
    held = analyse_torques({j: np.full(9, v) for j, v in zip(("left_hip", "left_knee", "right_hip", "right_knee"),
                                                              (20.0, 160.0, -15.0, 120.0))}, 0.02, GEO)
    np.testing.assert_allclose(held.joints["left_knee"].motor_nm[2:-2], -knee_by_hand, rtol=1e-12)
