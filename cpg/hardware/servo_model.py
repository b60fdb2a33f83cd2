"""The virtual servos in Python: the oracle for firmware/virtual/servo_model.c.

Pulse -> commanded angle -> calibration error (gain, offset) -> a first-order lag whose
speed is capped at the no-load slew rate, integrated in fixed sub-steps -> 10-bit ADC,
all in Q16.16 integer degrees. Written independently of the C, with Python integers
(C's truncating division spelled out), so a test can demand equality.
"""

from __future__ import annotations

import numpy as np

from . import protocol as p

Q16 = 65536
NEUTRAL_Q16 = [round(v * Q16) for v in p.NEUTRAL_DEG]


def _cdiv(a: int, b: int) -> int:
    """C integer division: truncates toward zero."""
    q = abs(a) // abs(b)
    return q if (a >= 0) == (b > 0) else -q


def _target(pulse_us: int, j: int, c: dict) -> int:
    commanded = NEUTRAL_Q16[j] + _cdiv((int(pulse_us) - p.PULSE_CENTRE_US) * Q16, p.PULSE_US_PER_DEG)
    return ((c["cal_gain_q16"][j] * commanded) >> 16) + c["cal_offset_q16"][j]


def _adc(pos: int, j: int) -> int:
    counts = p.ADC_CENTRE + ((_cdiv((pos - NEUTRAL_Q16[j]) * p.ADC_MAX, p.ADC_SPAN_DEG) + Q16 // 2) >> 16)
    return min(max(counts, 0), p.ADC_MAX)


def simulate_adc(pulse_us, constants: dict, *, tick_us: int = p.TICK_US, start_adc=None) -> np.ndarray:
    """ADC counts (N, 4) read at the start of each tick, for pulses (N, 4) set after each read.

    Starts from rest at the straight-leg pose of a fresh boot, or, given ``start_adc``, at the
    positions those first readings stand for (then only equality up to the first reading's
    rounding can be expected until the lag has forgotten it).
    """
    pulse_us = np.asarray(pulse_us, dtype=np.int64)
    home = [p.PULSE_CENTRE_US + round((p.HOME_DEG[j] - p.NEUTRAL_DEG[j]) * p.PULSE_US_PER_DEG) for j in range(4)]
    pos = [_target(home[j], j, constants) for j in range(4)]
    if start_adc is not None:
        pos = [NEUTRAL_Q16[j] + _cdiv((int(start_adc[j]) - p.ADC_CENTRE) * p.ADC_SPAN_DEG * Q16, p.ADC_MAX) for j in range(4)]
    out = np.empty((len(pulse_us), 4), dtype=np.int64)
    steps = tick_us // constants["step_us"]
    for i, row in enumerate(pulse_us):
        out[i] = [_adc(pos[j], j) for j in range(4)]
        for j in range(4):
            target, cap = _target(row[j], j, constants), constants["slew_step_q16"][j]
            for _ in range(steps):
                move = ((target - pos[j]) * constants["lag_gain_q16"]) >> 16
                pos[j] += min(max(move, -cap), cap)
    return out
