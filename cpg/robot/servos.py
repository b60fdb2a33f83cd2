"""The RedBot's servos (thesis table01): stall torque and no-load speed per joint.

The servo table gives, per supply voltage, the maximum torque (N m) and the time to turn
60 degrees without load (s / 60 deg); the speed limit is 60 deg / that time. The torque
analysis and the physics model both read the servos from here, so the numbers have one
source: data/thesis/table01_servos.csv.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from cpg.errors import UserError

JOINTS = ("left_hip", "left_knee", "right_hip", "right_knee")
#: The nominal angle -> pulse mapping of the RedBot's servos: 1500 us at a joint's neutral, 10 us
#: per degree (docs/protocol.md, "Angles"), until a calibration replaces it.
PULSE_CENTRE_US, PULSE_US_PER_DEG = 1500, 10
#: The pulses the servos may be sent (us), the one home of these limits: 1500 +- 900 us is +-90 deg
#: at the nominal mapping, the hips' mechanical stops (thesis: hips +-90 deg about vertical; the
#: knees' 60 .. 180 deg lie inside). The 500 .. 2500 us that generic hobby servos accept would drive
#: a joint into its stop and stall its servo. The C link clamps to the same numbers
#: (firmware/link/protocol.h LINK_PULSE_MIN_US / LINK_PULSE_MAX_US).
PULSE_MIN_US, PULSE_MAX_US = 600, 2400
#: The potentiometer on each servo's output shaft read by the 10-bit ADC (docs/protocol.md, "Angles"):
#: ADC_SPAN_DEG over 0 .. ADC_MAX, ADC_CENTRE at the joint's neutral angle (JOINTS order; also the angle of a
#: 1500 us pulse). The host link, the physics plant and the physics sensors read this one mapping.
ADC_CENTRE, ADC_MAX, ADC_SPAN_DEG = 512, 1023, 270
NEUTRAL_DEG = (0.0, 135.0, 0.0, 135.0)


def nominal_pulse_us(angle_deg, joint: str, centre_us: float = PULSE_CENTRE_US, us_per_deg: float = PULSE_US_PER_DEG):
    """The nominal angle -> pulse mapping (before calibration), the one both the serial link (`cpg.hardware.protocol`,
    firmware/link) and the firmware export's placeholder calibration use: `centre_us` at the joint's neutral angle
    (`NEUTRAL_DEG`), `us_per_deg` per degree. `joint` is a RedBot joint name (`JOINTS`)."""
    if joint not in JOINTS:
        raise UserError(f"servo mapping: {joint!r} is not a RedBot joint ({', '.join(JOINTS)}): its neutral angle "
                        "(the angle of a 1500 us pulse) is unknown")
    return centre_us + us_per_deg * (angle_deg - NEUTRAL_DEG[JOINTS.index(joint)])


def adc_to_deg(adc, joint: int):
    """The joint angle a potentiometer reading stands for (nominal mapping, before calibration)."""
    return NEUTRAL_DEG[joint] + (adc - ADC_CENTRE) * (ADC_SPAN_DEG / ADC_MAX)


#: supply voltage -> the column suffix table01 uses for it
_SUPPLIES = {4.8: "4p8V", 6.0: "6V"}


@dataclass(frozen=True)
class Servo:
    joint: str
    model: str
    max_torque_nm: float
    s_per_60deg: float
    mass_kg: float

    @property
    def max_speed_rad_s(self) -> float:
        """No-load speed: 60 degrees in `s_per_60deg` seconds."""
        return (math.pi / 3.0) / self.s_per_60deg


def load_servos(path: str | Path, supply_v: float = 6.0) -> dict[str, Servo]:
    """table01 at `supply_v` (4.8 or 6 V) as joint -> Servo, for the four joints."""
    from cpg.io.tables import read_table

    suffix = _SUPPLIES.get(float(supply_v))
    if suffix is None:
        raise UserError(f"{path}: table01 lists servos at {', '.join(f'{v:g}' for v in _SUPPLIES)} V, not {supply_v!r} V")
    torque, speed = f"max_torque_Nm_{suffix}", f"speed_s_per_60deg_{suffix}"
    df = read_table(path, ("joint", "servo", torque, speed, "mass_g"), text=("joint", "servo"))
    servos: dict[str, Servo] = {}
    for k, row in enumerate(df.itertuples(index=False)):
        joint = str(row.joint).strip()
        where = f"{path}: row {k + 2} (joint {joint})"
        if joint in servos:
            raise UserError(f"{where}: joint listed twice")
        values = {c: float(getattr(row, c)) for c in (torque, speed, "mass_g")}
        for c, v in values.items():
            if not (math.isfinite(v) and v > 0):
                raise UserError(f"{where}, column {c!r}: {getattr(row, c)!r} is not a positive number")
        servos[joint] = Servo(joint, str(row.servo), values[torque], values[speed], values["mass_g"] * 1e-3)
    missing = [j for j in JOINTS if j not in servos]
    if missing:
        raise UserError(f"{path}: no servo for joint(s) {', '.join(missing)}")
    return {j: servos[j] for j in JOINTS}
