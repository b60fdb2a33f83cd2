"""The walking networks of thesis chapter 13, built from parameters.

Each builder returns a `Topology`: the `Network` plus the `JointMapping` that turns its
motor neurons into hip and knee angles. The figures' wiring did not survive text
extraction; the wiring below is derived from the stated phase relations and is
explained, with diagrams and measured phases, in docs/networks.md.

Timing (cycle phase 0 = onset of CPG1's burst): an oscillator's burst occupies about
half a period. Feed-forward inhibition from oscillator X silences a tonically driven
motor neuron while X bursts, so the motor neuron bursts in X's silent half ("I180").
A huge weight (table08's I270 = -5e8) throws the motor neuron's potential so far
down that it recovers only about a quarter period after X's burst, so its burst starts
~90 deg later than an I180 neuron's ("I270"). Canonical 2 / Double Bump 2 get the same
delay from a slightly larger "I180+" plus a small "I90" from the other oscillator
neuron, which holds the neuron down for the first quarter of its free half.

Left/right: CPG1-CPG2 is the left pair (mutual inhibition, the HCO). The right pair
CPG3-CPG4 is entrained in antiphase: CPG1 inhibits CPG3 (so CPG3 bursts with CPG2) and
CPG3 inhibits CPG4 (so CPG4 bursts with CPG1). CPG4 does *not* inhibit CPG3: with both
CPG1 and CPG4 inhibiting it CPG3 would get twice CPG2's inhibition and drift 20+ deg off
antiphase at 1-1.5 Hz (measured); this way CPG3 sees exactly CPG2's input, left-right
antiphase is exact and the stage-1 frequency is kept.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

from cpg.model.readout import Joint, JointMapping
from cpg.errors import UserError
from cpg.model.readout import FilterParams
from cpg.model.builders import half_centre, neuron as _neuron
from cpg.model.network import Connection, Network, Neuron, t_reset_for

HIP_RANGE_DEG = (-10.0, 35.0)
KNEE_RANGE_DEG = (120.0, 180.0)
#: The frequency of the thesis' printed walking networks and half-centre: tables 08 and 09 (chapter 13, Figures 36,
#: 38, 41) and table07's half-centre (10.2), the one the human controller's `hco: table07` uses.
THESIS_TABLES_HZ = 1.5
#: Thesis' Double Bump filter (chapter 13), used for every 1.5 Hz reproduction.
DEFAULT_FILTER = FilterParams(fc1=15.0, fc2=2.0, A=140.0, B=15.0)



@dataclass(frozen=True)
class Topology:
    network: Network
    joints: JointMapping
    #: neuron -> (oscillator it follows, expected burst-onset lag after that oscillator's onset, deg)
    expected_phase: Mapping[str, tuple[str, float]] = field(default_factory=dict)

    def with_filters(self, hip: FilterParams, knee: FilterParams) -> "Topology":
        mapping = self.joints
        for name in mapping.names:
            mapping = mapping.with_filter(name, hip if name.endswith("hip") else knee)
        return Topology(self.network, mapping, self.expected_phase)

    def with_joint_filters(self, filters: Mapping[str, FilterParams]) -> "Topology":
        """The same network with the named joints' filters replaced."""
        mapping = self.joints
        for name, params in filters.items():
            mapping.joint(name)
            mapping = mapping.with_filter(name, params)
        return Topology(self.network, mapping, self.expected_phase)

    def network_with_joints(self) -> Network:
        """The network with its joint mapping in `meta`, ready for `save_network`-like writers."""
        from dataclasses import replace

        return replace(self.network, meta={**self.network.meta, **self.joints.to_dict()})


def _oscillators(osc: Mapping[str, float], i_osc: float) -> tuple[list[Neuron], list[Connection]]:
    """The left half-centre CPG1-CPG2 and the right pair CPG3-CPG4 entrained in antiphase (module docstring)."""
    neurons, links = half_centre(osc, i_osc)
    neurons += [_neuron("CPG3", osc), _neuron("CPG4", osc)]
    links += [Connection("CPG1", "CPG3", i_osc), Connection("CPG3", "CPG4", i_osc)]
    return neurons, links


def _delayed(target: str, late: str, early: str, knee: Mapping[str, float]) -> list[Connection]:
    """Links making `target` burst ~90 deg after `early`'s onset (i.e. inside `early`'s burst).

    `late` is the oscillator neuron in antiphase to `early`. `knee` holds either
    {"I270": w} (one huge link from `late`) or {"I180plus": w1, "I90": w2}.
    """
    if set(knee) == {"I270"}:
        return [Connection(late, target, knee["I270"])]
    if set(knee) == {"I180plus", "I90"}:
        return [Connection(late, target, knee["I180plus"]), Connection(early, target, knee["I90"])]
    raise UserError(f"knee delay weights must be {{I270}} or {{I180plus, I90}}, got {sorted(knee)}")


def _joint(name: str, terms: dict[str, float], flt: FilterParams) -> Joint:
    lo, hi = HIP_RANGE_DEG if name.endswith("hip") else KNEE_RANGE_DEG
    return Joint(name, tuple(terms.items()), lo, hi, flt)


def canonical(osc: Mapping[str, float], motor: Mapping[str, float], i_osc: float, i180: float,
              knee: Mapping[str, float], flt: FilterParams = DEFAULT_FILTER, name: str = "canonical",
              knee_motor: Mapping[str, float] | None = None) -> Topology:
    """Canonical network: 4 oscillators, per leg hip flexor/extensor and knee flexor/extensor.

    Left: LHF bursts with CPG1 (inhibited by CPG2), LHE with CPG2; the knee extensor LKE
    ~90 deg after LHF, the flexor LKF ~90 deg after LHE, so the knee angle (+ = straight)
    lags the hip angle: straight in stance, bent in swing. Right leg: the same on CPG3/CPG4.
    `knee` = {"I270": w} for the Canonical network, {"I180plus": w1, "I90": w2} for Canonical 2.
    `knee_motor` (default `motor`) are the knee neurons' parameters: in the Canonical
    application they are stage 2's p = 90 deg neuron, whose I23 link from CPG2 is the I270 link.
    """
    neurons, links = _oscillators(osc, i_osc)
    expected = {}
    for side, (fl, ex) in {"L": ("CPG1", "CPG2"), "R": ("CPG3", "CPG4")}.items():
        hf, he, kf, ke = (f"{side}{j}" for j in ("HF", "HE", "KF", "KE"))
        neurons += [_neuron(n, motor) for n in (hf, he)] + [_neuron(n, knee_motor or motor) for n in (kf, ke)]
        links += [Connection(ex, hf, i180), Connection(fl, he, i180)]
        links += _delayed(ke, ex, fl, knee) + _delayed(kf, fl, ex, knee)
        expected.update({hf: (fl, 0.0), he: (ex, 0.0), ke: (fl, 90.0), kf: (ex, 90.0)})
    net = Network(tuple(neurons), tuple(links), name=name)
    joints = JointMapping((
        _joint("left_hip", {"LHF": 1.0, "LHE": -1.0}, flt),
        _joint("left_knee", {"LKE": 1.0, "LKF": -1.0}, flt),
        _joint("right_hip", {"RHF": 1.0, "RHE": -1.0}, flt),
        _joint("right_knee", {"RKE": 1.0, "RKF": -1.0}, flt),
    ))
    return Topology(net, joints, expected)


#: In the Double Bump knee the single flexor opposes two extensors, so it counts twice:
#: during its burst the knee signal is then negative (flexion) and not merely zero.
DOUBLE_BUMP_FLEXOR_GAIN = 2.0


def double_bump(osc: Mapping[str, float], motor: Mapping[str, float], i_osc: float, i180: float,
                knee: Mapping[str, float], flt: FilterParams = DEFAULT_FILTER, name: str = "double_bump") -> Topology:
    """Double Bump network: 4 oscillators + 3 motor neurons per leg.

    MN1 = hip extensor and knee extensor (bursts with CPG2), MN2 = hip flexor and knee
    extensor (with CPG1), MN3 = knee flexor ~90 deg after MN1's onset (late stance), so
    its filtered flexion peaks as the hip starts to swing forward; MN4-MN6 mirror them
    on CPG3/CPG4. The extensor drive sags in the sparse tail of MN2's burst, which gives
    the small flexion just after the hip's turn into stance.
    """
    neurons, links = _oscillators(osc, i_osc)
    expected = {}
    for (ext, flx, kfl), (fl, ex) in (
        (("MN1", "MN2", "MN3"), ("CPG1", "CPG2")),
        (("MN4", "MN5", "MN6"), ("CPG3", "CPG4")),
    ):
        neurons += [_neuron(n, motor) for n in (ext, flx, kfl)]
        links += [Connection(fl, ext, i180), Connection(ex, flx, i180)]
        links += _delayed(kfl, fl, ex, knee)
        expected.update({ext: (ex, 0.0), flx: (fl, 0.0), kfl: (ex, 90.0)})
    net = Network(tuple(neurons), tuple(links), name=name)
    g = DOUBLE_BUMP_FLEXOR_GAIN
    joints = JointMapping((
        _joint("left_hip", {"MN2": 1.0, "MN1": -1.0}, flt),
        _joint("left_knee", {"MN1": 1.0, "MN2": 1.0, "MN3": -g}, flt),
        _joint("right_hip", {"MN5": 1.0, "MN4": -1.0}, flt),
        _joint("right_knee", {"MN4": 1.0, "MN5": 1.0, "MN6": -g}, flt),
    ))
    return Topology(net, joints, expected)


def reduced(osc: Mapping[str, float], motor: Mapping[str, float], i_osc: float, knee: Mapping[str, float],
            kind: str = "canonical", flt: FilterParams = DEFAULT_FILTER, name: str | None = None) -> Topology:
    """The four-neuron form (thesis Figure 43) that ran on the microcontroller.

    Symmetry: the left hip flexor bursts with the right hip extensor, so the HCO CPG1-CPG2
    itself drives both hips (left = CPG1 - CPG2, right = CPG2 - CPG1). K1 bursts ~90 deg
    after CPG1, K2 ~90 deg after CPG2. Canonical: left knee = K1 - K2 (K1 is the left
    knee extensor and the right knee flexor). Double Bump: K2 (after the left hip
    extensor CPG2) is the left knee flexor, K1 the right one, and the hip neurons are
    both knees' extensors.
    """
    if kind not in ("canonical", "double_bump"):
        raise UserError(f"reduced network: kind must be 'canonical' or 'double_bump', got {kind!r}")
    neurons, links = half_centre(osc, i_osc)
    neurons += [_neuron(n, motor) for n in ("K1", "K2")]
    links += _delayed("K1", "CPG2", "CPG1", knee) + _delayed("K2", "CPG1", "CPG2", knee)
    net = Network(tuple(neurons), tuple(links), name=name or f"reduced_{kind}")
    if kind == "canonical":
        knees = ({"K1": 1.0, "K2": -1.0}, {"K2": 1.0, "K1": -1.0})
    else:
        g = DOUBLE_BUMP_FLEXOR_GAIN
        knees = ({"CPG1": 1.0, "CPG2": 1.0, "K2": -g}, {"CPG1": 1.0, "CPG2": 1.0, "K1": -g})
    joints = JointMapping((
        _joint("left_hip", {"CPG1": 1.0, "CPG2": -1.0}, flt),
        _joint("left_knee", knees[0], flt),
        _joint("right_hip", {"CPG2": 1.0, "CPG1": -1.0}, flt),
        _joint("right_knee", knees[1], flt),
    ))
    return Topology(net, joints, {"K1": ("CPG1", 90.0), "K2": ("CPG2", 90.0)})


def thesis_1p5hz(table08: Mapping[str, Mapping[str, float]], table09: Mapping[str, Mapping[str, float]],
                 flt: FilterParams = DEFAULT_FILTER) -> dict[str, Topology]:
    """The six networks with the thesis' 1.5 Hz parameters (tables 08 and 09 rows by group).

    Each table argument maps "oscillators"/"motor" to a row dict with the neuron fields,
    t_reset_s, I_oscillator, I180 and I270 (table08) or I180plus, I90 (table09).
    """
    def cell(row):
        return {f: float(row[f]) for f in ("vthresh", "a", "b", "ginc", "d", "tau", "c")} | {
            "t_reset": float(row["t_reset_s"])}

    o8, m8 = cell(table08["oscillators"]), cell(table08["motor"])
    o9, m9 = cell(table09["oscillators"]), cell(table09["motor"])
    i_osc8, i180_8 = float(table08["oscillators"]["I_oscillator"]), float(table08["motor"]["I180"])
    i_osc9, i180_9 = float(table09["oscillators"]["I_oscillator"]), float(table09["motor"]["I180"])
    k270 = {"I270": float(table08["motor"]["I270"])}
    k2 = {"I180plus": float(table09["motor"]["I180plus"]), "I90": float(table09["motor"]["I90"])}
    return {
        "canonical": canonical(o8, m8, i_osc8, i180_8, k270, flt, "canonical"),
        "canonical2": canonical(o9, m9, i_osc9, i180_9, k2, flt, "canonical2"),
        "double_bump": double_bump(o8, m8, i_osc8, i180_8, k270, flt, "double_bump"),
        "double_bump2": double_bump(o9, m9, i_osc9, i180_9, k2, flt, "double_bump2"),
        "reduced_canonical": reduced(o9, m9, i_osc9, k2, "canonical", flt, "reduced_canonical"),
        "reduced_double_bump": reduced(o9, m9, i_osc9, k2, "double_bump", flt, "reduced_double_bump"),
    }


#: Cells `thesis_1p5hz` reads from each group's row, besides the neuron fields and t_reset_s.
_THESIS_CELLS = (
    {"oscillators": ("I_oscillator",), "motor": ("I180", "I270")},  # table08
    {"oscillators": ("I_oscillator",), "motor": ("I180", "I180plus", "I90")},  # table09
)


def read_thesis_tables(table08_csv, table09_csv) -> tuple[dict, dict]:
    """Rows of table08/table09 keyed "oscillators" / "motor" (by their group label)."""
    import pandas as pd

    from cpg.io.tables import read_table

    neuron_cells = ("vthresh", "a", "b", "ginc", "d", "tau", "c", "t_reset_s")
    out = []
    for path, cells in zip((table08_csv, table09_csv), _THESIS_CELLS):
        numeric = neuron_cells + tuple(dict.fromkeys(c for group in cells.values() for c in group))
        df = read_table(path, ("group",) + numeric, text=("group",))
        rows = {}
        for k, row in enumerate(df.to_dict("records")):
            key = "oscillators" if str(row["group"]).startswith("oscillators") else "motor"
            if key in rows:
                raise UserError(f"{path}: row {k + 2}: a second {key} row (group {row['group']!r})")
            for c in neuron_cells + cells[key]:
                if pd.isna(row[c]):
                    raise UserError(f"{path}: row {k + 2} ({key}), column {c!r}: empty, but the {key} row needs it")
            rows[key] = {c: (None if pd.isna(v) else float(v)) for c, v in row.items() if c in numeric}
        if set(rows) != {"oscillators", "motor"}:
            raise UserError(f"{path}: expected an oscillators row and a motor neurons row")
        out.append(rows)
    return out[0], out[1]


def stage_oscillator(row: Mapping[str, float], frequency_hz: float) -> dict[str, float]:
    """Stage-1/2 neuron parameters (GA table row) as IFA2 neuron fields: t_reset = 11/(24 f), c = 0."""
    missing = [f for f in ("vthresh", "a", "b", "ginc", "d", "tau") if f not in row]
    if missing:
        raise UserError(f"stage parameters for {frequency_hz} Hz: missing column(s) {', '.join(missing)}")
    return {f: float(row[f]) for f in ("vthresh", "a", "b", "ginc", "d", "tau")} | {
        "c": 0.0, "t_reset": t_reset_for(frequency_hz)}
