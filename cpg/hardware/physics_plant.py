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
- potentiometers: the shaft angle as the divider's wiper voltage (the pot spans
  `ADC_SPAN_DEG` over the ADC's range, its middle at the joint's neutral angle), with
  Gaussian noise (`adc_noise_counts`, in counts; seeded), quantised by the 10-bit ADC (round
  to the nearest count, clipped to 0 .. 1023: the nominal mapping of docs/protocol.md);
- foot switches: closed while the foot's normal force exceeds
  `cpg.physics.recording.SWITCH_THRESHOLD_N`; shin switches: the model's shins do not collide
  (their capsules have no contact), so they stay open;
- delay: the sensors read at the start of tick i are those of tick i - `delay_ticks`
  (0: the state at that instant).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from cpg.errors import UserError
from cpg.physics.recording import SWITCH_THRESHOLD_N
from cpg.physics.simulate import KNEE_OFFSET_DEG, Simulator, servo_torques

from . import protocol as p

#: switch bits in the SAMPLE (protocol v2) and on the plant pipe: table03's four switches
SWITCH_BITS = ("left_foot", "right_foot", "left_shin", "right_shin")


@dataclass(frozen=True)
class SensorSettings:
    """The RedBot's sensors as the plant reads them (see the module docstring)."""

    adc_noise_counts: float = 0.5
    delay_ticks: int = 0
    switch_threshold_n: float = SWITCH_THRESHOLD_N
    seed: int = 0

    def __post_init__(self):
        if not (np.isfinite(self.adc_noise_counts) and self.adc_noise_counts >= 0):
            raise UserError(f"physics plant: adc_noise_counts must be >= 0, got {self.adc_noise_counts!r}")
        if int(self.delay_ticks) != self.delay_ticks or not 0 <= self.delay_ticks <= 50:
            raise UserError(f"physics plant: delay_ticks must be a whole number 0 .. 50, got {self.delay_ticks!r}")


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


def adc_counts(angle_deg: np.ndarray, noise_counts: np.ndarray | float = 0.0) -> np.ndarray:
    """10-bit ADC counts of the potentiometers at these angles (docs/protocol.md's nominal mapping), noise added
    before the quantiser."""
    neutral = np.asarray(p.NEUTRAL_DEG)
    exact = p.ADC_CENTRE + (np.asarray(angle_deg) - neutral) * (p.ADC_MAX / p.ADC_SPAN_DEG) + noise_counts
    return np.clip(np.floor(exact + 0.5), 0, p.ADC_MAX).astype(np.int64)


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
        self.d = sim.initial_state(np.asarray(start_deg, dtype=np.float64))
        home = [p.PULSE_CENTRE_US + round((start_deg[j] - p.NEUTRAL_DEG[j]) * p.PULSE_US_PER_DEG) for j in range(4)]
        self.pulse_us = np.array(home, dtype=np.int64)
        self.setpoint_rad = to_mujoco_rad(pulse_setpoint_deg(self.pulse_us))
        self.step = 0
        self.rng = np.random.default_rng(sensors.seed)
        self._normal = np.zeros(2)
        self._readings: deque = deque(maxlen=sensors.delay_ticks + 1)
        self._readings.append(self._read_now())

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
            d.ctrl[:] = tau
            mujoco.mj_step(sim.model, d)
            self.step += 1
        self._readings.append(self._read_now())

    def _foot_normal_n(self) -> np.ndarray:
        sim, d = self.sim, self.d
        normal = np.zeros(2)
        force6 = np.zeros(6)
        for c in range(d.ncon):
            g = d.contact.geom[c]
            for foot, geom in enumerate(sim.foot_geoms):
                if int(g[0]) == geom or int(g[1]) == geom:
                    sim.mujoco.mj_contactForce(sim.model, d, c, force6)
                    normal[foot] += force6[0]
        return normal

    def joint_deg(self) -> np.ndarray:
        return to_redbot_deg(self.d.qpos[self.sim.joint_qpos_slice])

    def _read_now(self) -> tuple[np.ndarray, int]:
        noise = self.rng.normal(0.0, self.sensors.adc_noise_counts, 4) if self.sensors.adc_noise_counts else 0.0
        adc = adc_counts(self.joint_deg(), noise)
        self.foot_normal_n = self._foot_normal_n()
        feet = self.foot_normal_n > self.sensors.switch_threshold_n
        bits = int(feet[0]) | (int(feet[1]) << 1)  # shins (bits 2, 3) never touch in the model
        return adc, bits

    def adc(self) -> np.ndarray:
        """The four ADC counts (JOINTS order) the firmware reads now (after the sensor delay)."""
        return self._readings[0][0].copy()

    def switches(self) -> int:
        """The switch bits (SWITCH_BITS order) the firmware reads now (after the sensor delay)."""
        return self._readings[0][1]
