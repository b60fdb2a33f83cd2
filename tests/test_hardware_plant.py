"""The physics plant (cpg.hardware.physics_plant): the MuJoCo RedBot stepped tick by tick from pulse widths.

Oracle: `Simulator.run` of the same commands (the angles the pulses stand for, docs/protocol.md)
in one call; the plant must reproduce its trajectory bit for bit, and its sensors must be the
trajectory's angles and foot forces at the tick ends through the documented ADC and switch rules.
"""

from pathlib import Path

import numpy as np
import pytest

from cpg.errors import UserError
from cpg.hardware import protocol as p
from cpg.hardware.physics_plant import PhysicsPlant, SensorSettings, adc_counts
from cpg.physics import Commands, Simulator
from cpg.physics.recording import SWITCH_THRESHOLD_N
from cpg.robot import load_geometry, load_servos

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def sim():
    return Simulator(load_geometry(ROOT / "data" / "thesis" / "redbot_geometry.csv"),
                     load_servos(ROOT / "data" / "thesis" / "table01_servos.csv"))


def stepping_pulses(n_ticks: int = 75) -> np.ndarray:
    """Integer pulses of a stepping pattern: hips swing +-20 deg in antiphase, knees bend to 140 deg in swing."""
    t = np.arange(n_ticks) * 0.02
    phase = 2 * np.pi * 1.0 * t
    hip = 20 * np.sin(phase)
    knee_l = 180 - 40 * np.clip(np.sin(phase), 0, None)
    knee_r = 180 - 40 * np.clip(-np.sin(phase), 0, None)
    deg = np.stack([hip, knee_l, -hip, knee_r], axis=1)
    return np.rint(p.PULSE_CENTRE_US + (deg - np.asarray(p.NEUTRAL_DEG)) * p.PULSE_US_PER_DEG).astype(np.int64)


def run_plant(sim, pulses, sensors=SensorSettings(adc_noise_counts=0.0)):
    start = [p.pulse_to_deg(float(pulses[0, j]), j) for j in range(4)]
    plant = PhysicsPlant(sim, sensors, start_deg=start)
    adc, switches, joints = [], [], []
    for row in pulses:
        adc.append(plant.adc())
        switches.append(plant.switches())
        for j in range(4):
            plant.set_pulse(j, row[j])
        plant.advance_tick()
        joints.append(plant.joint_deg())
    return np.array(adc), np.array(switches), np.array(joints), plant


@pytest.fixture(scope="module")
def stepping(sim):
    """The stepping pattern through `Simulator.run` (the oracle, and its tick ends) and through the plant, once."""
    pulses = stepping_pulses()
    angles = np.array([[p.pulse_to_deg(float(v), j) for j, v in enumerate(row)] for row in pulses])
    traj = sim.run(Commands(angles, 0.02))
    return traj, slice(traj.steps_per_tick - 1, None, traj.steps_per_tick), run_plant(sim, pulses)


def test_plant_reproduces_simulator_run_bit_for_bit(stepping):
    traj, at, (_, _, joints, plant) = stepping
    np.testing.assert_array_equal(joints, traj.joint_deg[at])
    np.testing.assert_array_equal(plant.d.qpos, traj.qpos[-1])
    assert traj.contact.any(), "the pattern must put the feet on the floor, or the switch test below means nothing"


def test_sensors_are_the_trajectory_through_adc_and_switch_rules(stepping):
    traj, at, (adc, switches, _, _) = stepping
    # the reading at the start of tick i + 1 is the state at the end of tick i; counts by hand: 1023 / 270 per degree
    expected = np.clip(np.floor(512 + (traj.joint_deg[at] - np.array([0, 135, 0, 135])) * 1023 / 270 + 0.5), 0, 1023)
    np.testing.assert_array_equal(adc[1:], expected[:-1])
    feet = traj.normal_force_n[at] > SWITCH_THRESHOLD_N
    np.testing.assert_array_equal(switches[1:] & 1, feet[:-1, 0])
    np.testing.assert_array_equal((switches[1:] >> 1) & 1, feet[:-1, 1])
    assert (switches & 0b1100).max() == 0  # the model's shins never touch
    assert 0 < (switches & 3).sum() and switches.min() < 3  # switches change during the pattern


def test_delay_shifts_readings_and_noise_is_seeded(sim):
    pulses = stepping_pulses(30)
    adc0, sw0, _, _ = run_plant(sim, pulses)
    adc2, sw2, _, _ = run_plant(sim, pulses, SensorSettings(adc_noise_counts=0.0, delay_ticks=2))
    np.testing.assert_array_equal(adc2[3:], adc0[1:-2])
    np.testing.assert_array_equal(sw2[3:], sw0[1:-2])
    noisy_a, _, _, _ = run_plant(sim, pulses, SensorSettings(adc_noise_counts=2.0, seed=7))
    noisy_b, _, _, _ = run_plant(sim, pulses, SensorSettings(adc_noise_counts=2.0, seed=7))
    noisy_c, _, _, _ = run_plant(sim, pulses, SensorSettings(adc_noise_counts=2.0, seed=8))
    np.testing.assert_array_equal(noisy_a, noisy_b)
    assert not np.array_equal(noisy_a, noisy_c)
    err = noisy_a - adc0
    assert 1.0 < err.std() < 3.0 and abs(err.mean()) < 0.5  # the requested 2-count spread, quantised


def test_adc_clips_at_the_rails_and_bad_settings_are_refused():
    assert list(adc_counts(np.array([-200.0, 135.0, 200.0, 400.0]))) == [0, 512, 1023, 1023]
    with pytest.raises(UserError, match="delay_ticks"):
        SensorSettings(delay_ticks=-1)
    with pytest.raises(UserError, match="adc_noise_counts"):
        SensorSettings(adc_noise_counts=float("nan"))
