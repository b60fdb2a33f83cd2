"""The RedBot's sensors read from the MuJoCo model: the one sensor model of the physics (issue 22 item 1).

What the RedBot gives back each 20 ms tick (thesis table03, section 6.1): the potentiometers on
AN2..AN5 and the foot and shin switches on GPIO. `SensorReader` reads them from a `Simulator`'s
state; the physics plant behind the firmware (`cpg.hardware.physics_plant`) and the closed loop
(`cpg.physics.closed_loop`, `cpg.physics.batch.ControllerPopulation`) both read through it.

- potentiometers: the shaft angle as the divider's wiper voltage (the pot spans `ADC_SPAN_DEG`
  over the ADC's range, its middle at the joint's neutral angle: `cpg.robot.servos`' nominal
  mapping), with Gaussian noise (`adc_noise_counts`, in counts; seeded), quantised by the 10-bit
  ADC (round to the nearest count, clipped to 0 .. 1023); a controller hears the angle the firmware
  decodes from the counts (`adc_to_deg`): quantised to 270/1023 = 0.264 deg, noisy;
- foot switches: closed while the foot's normal force (the sum of `mj_contactForce` over the
  foot's contacts) exceeds `switch_threshold_n`; shin switches: the model's shins do not collide
  (their capsules have no contact), so they stay open (0.0);
- delay: a reading returned at tick i is the one taken `delay_ticks` readings earlier (0: now);
  before that many readings exist, the first one.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from cpg.errors import UserError
from cpg.model.inputs import SWITCHES, input_names
from cpg.robot import JOINTS
from cpg.robot.servos import ADC_CENTRE, ADC_MAX, ADC_SPAN_DEG, NEUTRAL_DEG

#: a foot switch closes above this normal force (N): a touch, not a weight
SWITCH_THRESHOLD_N = 0.1
#: the sample's names, `cpg.model.inputs.input_names(JOINTS)` without the tonic drive (the caller's): the switches, then
#: the angles
SAMPLE_NAMES = tuple(n for n in input_names(JOINTS) if n != "drive")
assert SAMPLE_NAMES == SWITCHES + tuple(f"{j}_angle" for j in JOINTS)
#: switch bits (SWITCHES order: bit k = SWITCHES[k]) as the SAMPLE of protocol v2 packs them
SWITCH_BITS = SWITCHES
_KNEE_OFFSET_DEG = 180.0  # cpg.physics.simulate.KNEE_OFFSET_DEG (the thesis' knee = 180 deg + MuJoCo's)
_OFFSET_DEG = np.array([_KNEE_OFFSET_DEG if j.endswith("knee") else 0.0 for j in JOINTS])
#: switch bits -> the four switch levels (0.0 / 1.0, SWITCHES order)
_SWITCH_LEVELS = np.array([[float((bits >> k) & 1) for k in range(len(SWITCHES))] for bits in range(1 << len(SWITCHES))])


@dataclass(frozen=True)
class SensorSettings:
    """The RedBot's sensors as the model reads them (see the module docstring)."""

    adc_noise_counts: float = 0.5
    delay_ticks: int = 0
    switch_threshold_n: float = SWITCH_THRESHOLD_N
    seed: int = 0

    def __post_init__(self):
        if not (np.isfinite(self.adc_noise_counts) and self.adc_noise_counts >= 0):
            raise UserError(f"physics sensors: adc_noise_counts must be >= 0, got {self.adc_noise_counts!r}")
        if int(self.delay_ticks) != self.delay_ticks or not 0 <= self.delay_ticks <= 50:
            raise UserError(f"physics sensors: delay_ticks must be a whole number 0 .. 50, got {self.delay_ticks!r}")
        if not (np.isfinite(self.switch_threshold_n) and self.switch_threshold_n >= 0):
            raise UserError(f"physics sensors: switch_threshold_n must be >= 0 N, got {self.switch_threshold_n!r}")


_NEUTRAL = np.asarray(NEUTRAL_DEG, dtype=np.float64)


def adc_counts(angle_deg: np.ndarray, noise_counts: np.ndarray | float = 0.0) -> np.ndarray:
    """10-bit ADC counts of the potentiometers at these angles (JOINTS order, RedBot degrees), noise added
    before the quantiser."""
    exact = ADC_CENTRE + (np.asarray(angle_deg) - _NEUTRAL) * (ADC_MAX / ADC_SPAN_DEG) + noise_counts
    return np.minimum(np.maximum(np.floor(exact + 0.5), 0.0), float(ADC_MAX)).astype(np.int64)  # round, clip to the rails


def decoded_deg(counts: np.ndarray) -> np.ndarray:
    """The joint angles (JOINTS order) the firmware decodes from ADC counts (the nominal mapping, `adc_to_deg`)."""
    return _NEUTRAL + (np.asarray(counts, dtype=np.float64) - ADC_CENTRE) * (ADC_SPAN_DEG / ADC_MAX)


class SensorReader:
    """A `Simulator`'s robot read through its sensors; one reader per run (its noise stream is seeded)."""

    def __init__(self, sim, settings: SensorSettings = SensorSettings()):
        if not isinstance(settings, SensorSettings):
            raise UserError(f"physics sensors: expected SensorSettings, got {type(settings).__name__}")
        self.sim, self.settings = sim, settings
        self.rng = np.random.default_rng(settings.seed)
        self.foot_normal_n = np.zeros(2)
        self._readings: deque = deque(maxlen=settings.delay_ticks + 1)
        self._force6 = np.zeros(6)
        self._feet = tuple(int(g) for g in sim.foot_geoms)

    def joint_deg(self, d) -> np.ndarray:
        """The true joint angles of state `d` (RedBot degrees, JOINTS order)."""
        return np.degrees(d.qpos[self.sim.joint_qpos_slice]) + _OFFSET_DEG

    def foot_normal(self, d) -> np.ndarray:
        """Per foot (left, right) the summed normal force of its contacts in state `d` (N)."""
        sim, force6 = self.sim, self._force6
        normal = np.zeros(2)
        ncon = d.ncon
        if not ncon:
            return normal
        geoms = d.contact.geom
        for c in range(ncon):
            g0, g1 = int(geoms[c, 0]), int(geoms[c, 1])
            for foot, geom in enumerate(self._feet):
                if g0 == geom or g1 == geom:
                    sim.mujoco.mj_contactForce(sim.model, d, c, force6)
                    normal[foot] += force6[0]
        return normal

    def _now(self, d) -> tuple[np.ndarray, int]:
        s = self.settings
        noise = self.rng.normal(0.0, s.adc_noise_counts, len(JOINTS)) if s.adc_noise_counts else 0.0
        adc = adc_counts(self.joint_deg(d), noise)
        self.foot_normal_n = self.foot_normal(d)
        left, right = self.foot_normal_n.tolist()
        threshold = s.switch_threshold_n
        return adc, int(left > threshold) | (int(right > threshold) << 1)  # shins (bits 2, 3) never touch in the model

    def read_counts(self, d) -> tuple[np.ndarray, int]:
        """Read the sensors now (one noise draw); return what the firmware sees after the delay: the ADC counts
        (JOINTS order) and the switch bits (SWITCH_BITS order)."""
        self._readings.append(self._now(d))
        adc, bits = self._readings[0]
        return adc.copy(), bits

    def levels(self, d) -> np.ndarray:
        """`read` as an array in `SAMPLE_NAMES` order (what the batch hands a population)."""
        adc, bits = self.read_counts(d)
        return levels_of(adc, bits)

    def read(self, d) -> dict[str, float]:
        """`read_counts` as a controller's sample: the switches 0.0 / 1.0 and `<joint>_angle` as the firmware
        decodes the counts (degrees); no `drive` (the caller adds it)."""
        return dict(zip(SAMPLE_NAMES, self.levels(d).tolist()))


def levels_of(adc: np.ndarray, bits: int) -> np.ndarray:
    """ADC counts and switch bits -> the sample's levels in `SAMPLE_NAMES` order (switches 0/1, decoded angles)."""
    out = np.empty(len(SAMPLE_NAMES))
    out[:len(SWITCHES)] = _SWITCH_LEVELS[bits]
    out[len(SWITCHES):] = _NEUTRAL + (adc - ADC_CENTRE) * (ADC_SPAN_DEG / ADC_MAX)  # decoded_deg
    return out
