"""What the GA stages record (cpg.protocols.stage_recordings): one recording per target, named by
frequency (and phase), lasting the configured periods, built from the target's genes."""

import pandas as pd
import pytest

from cpg.protocols.stage_recordings import label, stage1_recordings, stage2_recordings
from cpg.search.objectives import STAGE1_GENES, STAGE2_GENES

NET_KW = dict(h=0.002, integrator="split")
GENES1 = dict(zip(STAGE1_GENES, [0.4, 10.0, 20.0, 0.02, -25.0, 1.6, -2000.0][:len(STAGE1_GENES)]))


def test_label_keeps_two_decimals_in_a_file_name():
    assert [label(x) for x in (0.5, 1.1, 3.25, 37)] == ["0p50", "1p10", "3p25", "37p00"]


def test_stage1_recordings_name_and_time_each_oscillator():
    table = pd.DataFrame([{"frequency_hz": 0.5, **GENES1}, {"frequency_hz": 2.0, **GENES1}])
    runs = list(stage1_recordings(table, 3.0, NET_KW))
    assert [(name, duration, extra) for name, _, duration, extra in runs] == [
        ("f0p50hz", 6.0, {"frequency_hz": "0.5"}), ("f2p00hz", 1.5, {"frequency_hz": "2.0"})]
    assert all(net.h == 0.002 and net.integrator == "split" for _, net, _, _ in runs)


def test_stage2_recordings_use_the_oscillator_of_their_frequency(tmp_path):
    from cpg.protocols.sweeps import STAGE2_COLUMNS, oscillators_from_table

    oscillators = oscillators_from_table(pd.DataFrame([{"frequency_hz": 1.0, **GENES1}]))
    row = {c: 1.0 for c in STAGE2_COLUMNS} | {"frequency_hz": 1.0, "phase_deg": 45.0, "I23_scale": 1.0}
    row |= dict(zip(STAGE2_GENES, [0.4, 10.0, 20.0, 0.02, -25.0, 1.6, -3000.0][:len(STAGE2_GENES)]))
    path = tmp_path / "phases_at_1hz.csv"
    pd.DataFrame([row]).to_csv(path, index=False)
    ((name, net, duration, extra),) = stage2_recordings([path], oscillators, 2.0, NET_KW)
    assert name == "phases_at_1hz/f1p00hz_p45p00deg" and duration == pytest.approx(2.0)
    assert extra == {"frequency_hz": "1.0", "phase_deg": "45.0", "sweep": "phases_at_1hz"}
    assert net.n == 3
