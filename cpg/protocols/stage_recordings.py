"""Which runs the GA stages record (rules stage1_frequency_record / stage2_phase_record): the best
network of every target, its recording name, duration and metadata. The script simulates and
writes each one (`cpg.record.record_simulation`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterator, Mapping, Sequence

import pandas as pd

from cpg.io.tables import read_table
from cpg.model.network import Network
from cpg.protocols.sweeps import STAGE2_COLUMNS, oscillator_for
from cpg.search.objectives import STAGE1_GENES, STAGE2_GENES, stage1_network, stage2_network

#: (recording name without suffix, network, duration in s, metadata extra)
Recording = tuple[str, Network, float, dict]


def label(x: float) -> str:
    """A number in a file name: 1.5 -> "1p50"."""
    return f"{x:.2f}".replace(".", "p")


def stage1_recordings(stage1: pd.DataFrame, periods: float, net_kw: Mapping) -> Iterator[Recording]:
    """Every stage-1 oscillator, for `periods` of its frequency."""
    for row in stage1.itertuples(index=False):
        f = float(row.frequency_hz)
        net = stage1_network([getattr(row, g) for g in STAGE1_GENES], f, **net_kw)
        yield f"f{label(f)}hz", net, periods / f, {"frequency_hz": repr(f)}


def stage2_recordings(sweeps: Sequence[str | Path], oscillators: Mapping[float, object], periods: float,
                      net_kw: Mapping) -> Iterator[Recording]:
    """Every stage-2 network of every sweep table, named <sweep>/f<f>hz_p<phase>deg."""
    for path in sweeps:
        sweep = Path(path).stem
        for row in read_table(path, STAGE2_COLUMNS).itertuples(index=False):
            f, p = float(row.frequency_hz), float(row.phase_deg)
            net = stage2_network(oscillator_for(oscillators, f), [getattr(row, g) for g in STAGE2_GENES], f,
                                 float(row.I23_scale), **net_kw)
            yield (f"{sweep}/f{label(f)}hz_p{label(p)}deg", net, periods / f,
                   {"frequency_hz": repr(f), "phase_deg": repr(p), "sweep": sweep})
