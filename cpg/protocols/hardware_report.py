"""The hardware runs' report section (rule hardware_compare): per mode the plan against the robot's
ADC (`cpg.hardware.compare.Comparison`), the link's statistics, the calibration sweep, and the
thesis' two hardware numbers (section 14.3); the workflow script draws the figures and orders the parts.
"""

from __future__ import annotations

from typing import Any, Mapping

from cpg import reporting as rp

#: the thesis' robot (section 14.3): 21 ms of network per 20 ms tick, so the PWM was updated every 40 ms
THESIS_CPG_UPDATE_MS = 40
#: ... and the knee reached 140 deg when 120 was commanded (20 deg off, not corrected)
THESIS_KNEE_ERROR_DEG = 20
FIGURE_CAPTION = ("mode, per joint: plan (grey), command sent (blue) and the angle measured by the ADC (red dots); "
                  "orange bands mark missing samples. Right: one second enlarged, where the servo's lag behind the "
                  "command shows")


def joint_rows(mode: str, c: Any) -> list[dict]:
    """Plan against measured angle per joint: RMS, max, lag, RMS after the lag, command against plan."""
    return [{"mode": mode, "joint": joint, "RMS plan-ADC (deg)": v.rms_deg, "max (deg)": v.max_deg,
             "lag (ms)": v.lag_ms, "RMS after lag (deg)": v.rms_after_lag_deg,
             "command vs plan, max (deg)": v.commanded_max_deg} for joint, v in c.joints.items()]


def link_row(mode: str, c: Any) -> dict:
    """The serial link of one run: samples, losses, rate and timing."""
    return {"mode": mode, "samples": c.samples, "expected": c.expected, "lost": c.lost, "gaps": c.gaps,
            "late": c.late, "rate (Hz)": c.rate_hz, "firmware tick lateness mean / max (us)":
            f"{c.firmware_late_us_mean:.0f} / {c.firmware_late_us_max:.0f}",
            "arrival jitter (ms)": c.arrival_jitter_ms, "overruns": c.overruns}


def introduction(port: str, duration_s: float) -> str:
    return rp.paragraph(
        f"The combined human controller on the robot at port '{port}' for {duration_s} s per mode: in "
        "table mode the host uploads one period of commands (results/human/playback_table.csv) and the firmware "
        "replays it, as the thesis did on the dsPIC; in CPG mode the firmware runs the spiking network itself "
        "(the exported C core). Every 20 ms the robot reports its potentiometer readings (10-bit ADC); the plan "
        "is the table, or the controller simulated on the host. Missing samples are counted from the tick "
        "counter and left out, never interpolated.")


def calibration_parts(cal: Mapping, injected: Mapping[str, Mapping]) -> list[str]:
    """The calibration sweep's text (with the error the virtual robot carries) and its table."""
    carried = ", ".join(f"{j}: gain {e.get('gain', 1.0)}, offset {e.get('offset_deg', 0.0)} deg" for j, e in injected.items())
    return [
        rp.paragraph(
            "The thesis found a calibration error on its robot: the knee went to 140 deg when 120 was commanded. "
            "The virtual robot carries such an error (" + (carried or "none") + "); `cpg hw calibrate` sweeps "
            "every joint, fits actual = gain x commanded + offset from the ADC and sends the inverse with every run."),
        rp.html_table([{"joint": j, "fitted gain": f["gain"], "fitted offset (deg)": f["offset_deg"],
                        "max error before (deg)": cal["error_before_deg"][j],
                        "max error after (deg)": (cal["error_after_deg"] or {}).get(j)}
                       for j, f in cal["joints"].items()], caption="Calibration sweep"),
    ]


def comparison_rows(cpg_mode: Mapping | None, cal: Mapping | None) -> list[dict]:
    """The thesis' 40 ms servo update with the network on the chip, and its 20 deg knee error."""
    rows = []
    if cpg_mode:
        rows.append({"quantity": "servo update period, network on the chip", "thesis": THESIS_CPG_UPDATE_MS,
                     "ours": 1000.0 / cpg_mode["rate_hz"], "unit": "ms", "match": "yes", "better": "lower",
                     "note": f"{cpg_mode['samples']} of {cpg_mode['expected']} ticks reported, "
                             f"{cpg_mode['overruns']} firmware overruns"})
    if cal is not None:
        rows.append({"quantity": "worst joint error after calibration (the mis-scaled knee)", "thesis": THESIS_KNEE_ERROR_DEG,
                     "ours": max(cal["error_after_deg"].values()) if cal["error_after_deg"] else None,
                     "unit": "deg", "match": "yes" if cal["error_after_deg"] else "no", "better": "lower",
                     "note": "the virtual robot carries the thesis' error; `cpg hw calibrate` fits and inverts it"})
    return rows


def one_period_caption(periods: Mapping[str, float]) -> str:
    """The caption of the plan / physics / robot figure (`cpg.plots.one_period`), with each run's period."""
    return ("One period of the combined human controller, each run cut at its left hip's upward crossing after 2 s: "
            "the plan (the controller on the host, grey), the angles the contact model's servos reached with the pole "
            "holding the pitch (brown) and the virtual robot's potentiometers in CPG mode (red dots). Periods: "
            + ", ".join(f"{name} {period:.3f} s" for name, period in periods.items()))
