"""cpg.hardware.compare on recordings whose answer is known: a plan and a copy shifted by a whole
number of ticks, with samples taken out."""

import numpy as np
import pytest

from cpg.hardware import protocol as p
from cpg.hardware.compare import compare_runs, lag_ticks, plot_comparison
from cpg.record import Recorder, run_metadata

T = 0.02


def _write(tmp_path, shift_ticks: int, missing: list[int], offset_deg: float = 0.0):
    n = 300
    k = np.arange(n)
    plan = {j: 20 * np.sin(2 * np.pi * k / 33 + i) + (150 if "knee" in j else 0) for i, j in enumerate(p.JOINTS)}
    with Recorder(tmp_path / "plan.mcap", None, source="sim", metadata=run_metadata("t", source="sim")) as rec:
        rec.log_joint_angles(k * T, plan)
    keep = np.setdiff1d(k[shift_ticks:], missing)
    measured = {j: np.interp(keep - shift_ticks, k, v) + offset_deg for j, v in plan.items()}
    with Recorder(tmp_path / "run.mcap", None, source="hardware", metadata=run_metadata("t", source="hardware")) as rec:
        rec.log_joint_angles(keep * T, measured)
        rec.log_scalars(keep * T, "commanded", {j: v[keep] for j, v in plan.items()}, units="deg")
        rec.log_scalars(keep * T, "link", {"state": np.ones(len(keep)), "overruns": np.zeros(len(keep)),
                                           "late_us": np.full(len(keep), 100.0), "run_tick": keep}, units="")
        if missing:
            ends = [m + 1 for m in missing]
            rec.log_scalars(np.array(ends) * T, "gaps", {"lost_samples": np.ones(len(ends)), "overrun": np.zeros(len(ends))})
    return tmp_path / "plan.mcap", tmp_path / "run.mcap"


def test_lag_of_a_shifted_copy_is_the_shift():
    x = np.sin(np.arange(200) * 0.19)
    for shift in (0, 1, 3, 7):
        y = np.full_like(x, np.nan)
        y[shift:] = x[: len(x) - shift]
        assert lag_ticks(x, y) == pytest.approx(shift, abs=0.05)


def test_comparison_recovers_shift_offset_and_losses(tmp_path):
    missing = [40, 41, 100, 211]
    sim, hw = _write(tmp_path, shift_ticks=2, missing=missing, offset_deg=1.5)
    c = compare_runs(sim, hw)
    # by construction: ticks 2..299 ran (298), four of them never arrived, in three gaps (40-41, 100, 211),
    # each marked by a gap event
    assert c.expected == 298 and c.samples == 298 - len(missing)
    assert c.lost == c.expected - c.samples == len(missing) and c.gaps == 3 and c.lost_unmarked == 0
    for j, v in c.joints.items():
        assert v.lag_ms == pytest.approx(40.0, abs=1.0)
        assert v.rms_after_lag_deg == pytest.approx(1.5, abs=1e-6)  # the offset is all that is left
        assert v.commanded_max_deg == 0.0
        assert v.max_deg > 1.5
    assert c.firmware_late_us_mean == 100.0 and c.late is None  # no journal: no arrival times
    plot_comparison(sim, hw, tmp_path / "fig.png")
    assert (tmp_path / "fig.png").stat().st_size > 10_000
