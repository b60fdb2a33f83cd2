"""The virtual servos in Python: the oracle for firmware/virtual/servo_model.c.

Pulse -> commanded angle -> calibration error (gain, offset) -> a first-order lag whose
speed is capped at the no-load slew rate, integrated in fixed sub-steps -> 10-bit ADC.
Written independently of the C so that a test can check the virtual robot against it.
"""

from __future__ import annotations

import numpy as np

from . import protocol as p


def simulate_adc(pulse_us: np.ndarray, *, slew_deg_per_s, lag_s: float, gains, offsets_deg,
                 step_us: int = 1000, tick_us: int = p.TICK_US, start_deg=None) -> np.ndarray:
    """ADC counts (N, 4) read at the start of each tick, for pulses (N, 4) set after each read.

    Row 0's reading is the start position (default: the straight-leg pose of a fresh boot).
    """
    pulse_us = np.asarray(pulse_us, dtype=np.float64)
    n = len(pulse_us)
    neutral = np.array(p.NEUTRAL_DEG)
    gains, offsets = np.asarray(gains, float), np.asarray(offsets_deg, float)
    cap = np.asarray(slew_deg_per_s, float) * step_us * 1e-6
    k = step_us * 1e-6 / lag_s
    home_pulse = p.PULSE_CENTRE_US + (np.array(p.HOME_DEG) - neutral) * p.PULSE_US_PER_DEG
    pos = (gains * (neutral + (home_pulse - p.PULSE_CENTRE_US) / p.PULSE_US_PER_DEG) + offsets
           if start_deg is None else np.asarray(start_deg, float).copy())
    adc = np.empty((n, len(p.JOINTS)), dtype=np.int64)
    steps = tick_us // step_us
    for i in range(n):
        counts = p.ADC_CENTRE + (pos - neutral) * (p.ADC_MAX / p.ADC_SPAN_DEG)
        adc[i] = np.clip(np.floor(counts + 0.5), 0, p.ADC_MAX)
        target = gains * (neutral + (pulse_us[i] - p.PULSE_CENTRE_US) / p.PULSE_US_PER_DEG) + offsets
        for _ in range(steps):
            pos = pos + np.clip((target - pos) * k, -cap, cap)
    return adc
