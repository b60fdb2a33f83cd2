"""The physics plant: the MuJoCo RedBot (cpg.physics) behind the servo pulses, read through its sensors.

What the firmware gives a RedBot (pulse widths on OC1..OC4) and what the RedBot gives back
(table03: the potentiometers on AN2..AN5, the foot and shin switches on GPIO), one 20 ms tick
at a time:

- pulse -> setpoint: the link's mapping (docs/protocol.md, "Angles": 1500 us = the joint's
  neutral angle, 10 us per degree); the setpoint is the pulse in effect when the step's PWM
  frame began (`PhysicsSettings.pwm_period_s`), as `Simulator.run` does;
- the servos and the contact model per 1 ms step: `cpg.physics.simulate.servo_torques` and
  `mj_step` of the `Simulator`'s model (the same operations as `Simulator.run`, so the same
  pulses give the same trajectory, bit for bit, tested);
- the sensors: `cpg.physics.sensors.SensorReader`, the physics' one sensor model (potentiometers
  through the 10-bit ADC with seeded noise, foot switches on the foot's normal force, shins open,
  the delay); the plant reads it once at the start and after every tick.
"""

from __future__ import annotations

import numpy as np

from cpg.errors import UserError
from cpg.physics.sensors import SWITCH_BITS, SensorReader, SensorSettings, adc_counts
from cpg.physics.simulate import KNEE_OFFSET_DEG, Simulator, servo_torques

from . import protocol as p

__all__ = ["SWITCH_BITS", "PhysicsPlant", "SensorSettings", "adc_counts", "pulse_setpoint_deg", "to_mujoco_rad", "to_redbot_deg"]


_KNEES = [j for j, name in enumerate(p.JOINTS) if name.endswith("knee")]


def to_mujoco_rad(angles_deg: np.ndarray) -> np.ndarray:
    """RedBot degrees (JOINTS order) -> MuJoCo joint radians (knee 180 deg = straight = 0)."""
    out = np.array(angles_deg, dtype=np.float64)
    out[..., _KNEES] -= KNEE_OFFSET_DEG
    return np.radians(out)


def to_redbot_deg(q_rad: np.ndarray) -> np.ndarray:
    out = np.degrees(q_rad)
    out[..., _KNEES] += KNEE_OFFSET_DEG
    return out


def pulse_setpoint_deg(pulse_us: np.ndarray) -> np.ndarray:
    """Pulse widths (4,) -> the angles they command (deg, JOINTS order): the link's mapping."""
    return np.array([p.pulse_to_deg(float(pulse_us[j]), j) for j in range(len(p.JOINTS))])


class PhysicsPlant:
    """The MuJoCo RedBot stepped one servo tick at a time from pulse widths; its sensors read between ticks."""

    def __init__(self, sim: Simulator, sensors: SensorSettings = SensorSettings(), *,
                 start_deg=p.HOME_DEG, tick_us: int = p.TICK_US) -> None:
        self.sim, self.sensors = sim, sensors
        dt = float(sim.model.opt.timestep)
        spt = tick_us * 1e-6 / dt
        if abs(spt - round(spt)) > 1e-9 or round(spt) < 1:
            raise UserError(f"physics plant: the {tick_us} us tick is not a whole number of {dt!r} s steps")
        self.steps_per_tick = int(round(spt))
        self.steps_per_frame = int(round(sim.settings.pwm_period_s / dt))
        home = [p.PULSE_CENTRE_US + round((start_deg[j] - p.NEUTRAL_DEG[j]) * p.PULSE_US_PER_DEG) for j in range(4)]
        self.pulse_us = np.array(home, dtype=np.int64)
        #: per joint, the share of its servo's torque that reaches the joint (1; 0: a stalled servo, cpg.hardware.faults)
        self.torque_scale = np.ones(len(p.JOINTS))
        self._place(np.asarray(start_deg, dtype=np.float64))

    def _place(self, angles_deg: np.ndarray) -> None:
        self.d = self.sim.initial_state(angles_deg)
        self.setpoint_rad = to_mujoco_rad(pulse_setpoint_deg(self.pulse_us))
        self.step = 0
        self.reader = SensorReader(self.sim, self.sensors)  # a fresh noise stream and delay line
        self._read_now()

    def start_at_pulses(self) -> None:
        """Set the robot down at rest in the pose the pulses now set command, as `Simulator.run` starts (its
        `initial_state` of command 0), with a fresh sensor reader: the state of a new plant whose start pose is
        that command. `PlantLoop` calls it at the firmware's first running tick (docs/hardware.md)."""
        self._place(pulse_setpoint_deg(self.pulse_us))

    def set_pulse(self, joint: int, pulse_us: int) -> None:
        self.pulse_us[joint] = int(pulse_us)

    def advance_tick(self) -> None:
        """One servo tick of physics under the pulses now set; then the sensors are read."""
        sim, d, mujoco = self.sim, self.d, self.sim.mujoco
        jq, jd = sim.joint_qpos_slice, sim.joint_dof_slice
        for _ in range(self.steps_per_tick):
            if self.step % self.steps_per_frame == 0:
                self.setpoint_rad = to_mujoco_rad(pulse_setpoint_deg(self.pulse_us))
            tau, _ = servo_torques(self.setpoint_rad - d.qpos[jq], d.qvel[jd], sim.stall, sim.no_load, sim.dead_zone,
                                   sim.full_drive, sim.rate)
            d.ctrl[:] = tau * self.torque_scale  # x 1.0: the same bits as Simulator.run
            mujoco.mj_step(sim.model, d)
            self.step += 1
        self._read_now()

    def joint_deg(self) -> np.ndarray:
        return to_redbot_deg(self.d.qpos[self.sim.joint_qpos_slice])

    def _read_now(self) -> None:
        self._reading = self.reader.read_counts(self.d)
        self.foot_normal_n = self.reader.foot_normal_n

    def adc(self) -> np.ndarray:
        """The four ADC counts (JOINTS order) the firmware reads now (after the sensor delay)."""
        return self._reading[0].copy()

    def switches(self) -> int:
        """The switch bits (SWITCH_BITS order) the firmware reads now (after the sensor delay)."""
        return self._reading[1]
