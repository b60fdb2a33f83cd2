"""The readout's descriptions: which spike trains drive each joint, its filter and its range.

A `JointMapping` says, for every joint, which motor-neuron spike trains are summed
(with what gain: +1 flexor/extensor, or an evolved controller's weight), which
filter smooths the sum, and which angle range the result is scaled into. It lives
with the network: in a network file's ``meta: {joints: ...}`` section or in its own
YAML file (`load_joint_mapping`), in the layout `JointMapping.to_dict` writes:

    joints:
      - name: left_hip
        terms: {LHF: 1, LHE: -1}          # neuron name -> gain
        range_deg: [-10, 35]              # min, max
        filter: {fc1: 15, fc2: 2, A: 140, B: 15}

Sign convention: a positive sum drives the joint towards `max` of its range. The hip
range is [back, forward], so its flexor counts +1; the knee range is [bent, straight]
(180 = straight), so its *extensor* counts +1.

The engines that run these descriptions are `cpg.readout.filter` (the two-stage filter over
whole signals) and `cpg.readout.angles` (spike sums, batch angle runs).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

from cpg.errors import UserError
from cpg.io.yaml import read_yaml
from cpg.model.network import Network


@dataclass(frozen=True)
class FilterParams:
    """One joint's filter: stage cut-offs (Hz) and the interval-adaptive gains A, B (1/s)."""

    fc1: float
    fc2: float
    A: float = 0.0
    B: float = 0.0

    def __post_init__(self) -> None:
        for name in ("fc1", "fc2", "A", "B"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise UserError(f"filter: {name} must be a finite number, got {value!r}")
        if self.fc1 <= 0 or self.fc2 <= 0:
            raise UserError(f"filter: cut-off frequencies must be > 0 Hz, got fc1={self.fc1!r}, fc2={self.fc2!r}")
        if self.A < 0:
            raise UserError(f"filter: A must be >= 0 (it lengthens the first stage's RC), got {self.A!r}")


@dataclass(frozen=True)
class Joint:
    name: str
    terms: tuple[tuple[str, float], ...]
    min_angle: float
    max_angle: float
    filter: FilterParams

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "terms": {neuron: float(gain) for neuron, gain in self.terms},
            "range_deg": [float(self.min_angle), float(self.max_angle)],
            "filter": {"fc1": self.filter.fc1, "fc2": self.filter.fc2, "A": self.filter.A, "B": self.filter.B},
        }


@dataclass(frozen=True)
class JointMapping:
    joints: tuple[Joint, ...]

    @property
    def names(self) -> list[str]:
        return [j.name for j in self.joints]

    def joint(self, name: str) -> Joint:
        for j in self.joints:
            if j.name == name:
                return j
        raise UserError(f"joint mapping: no joint named {name!r} (have {', '.join(self.names)})")

    def check_against(self, net: Network) -> None:
        """Every summed neuron must exist in the network; cut-offs must lie below the step's Nyquist frequency."""
        known = set(net.names)
        nyquist = 1.0 / (2.0 * net.h)
        for j in self.joints:
            for neuron, _ in j.terms:
                if neuron not in known:
                    raise UserError(f"joint {j.name!r}: neuron {neuron!r} is not in network {net.name!r}")
            for key in ("fc1", "fc2"):
                fc = getattr(j.filter, key)
                if fc >= nyquist:
                    raise UserError(f"joint {j.name!r}: filter {key} = {fc!r} Hz is not below the Nyquist frequency "
                                    f"{nyquist:g} Hz of network {net.name!r}'s step h = {net.h!r} s")

    def with_filter(self, name: str, params: FilterParams) -> "JointMapping":
        return JointMapping(tuple(
            Joint(j.name, j.terms, j.min_angle, j.max_angle, params) if j.name == name else j for j in self.joints
        ))

    def to_dict(self) -> dict[str, Any]:
        return {"joints": [j.to_dict() for j in self.joints]}


#: Largest interval gain A or B of a joint filter (1/s); table15 uses at most 160.
MAX_FILTER_GAIN = 1.0e4


def _number(where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise UserError(f"{where} must be a finite number, got {value!r}")
    return float(value)


def joint_mapping_from_dict(data: Any, source: str = "joint mapping") -> JointMapping:
    """Parse and validate the ``joints`` layout described in the module docstring."""
    if not isinstance(data, Mapping) or not isinstance(data.get("joints"), list) or not data["joints"]:
        raise UserError(f"{source}: expected a mapping with a non-empty list 'joints'")
    joints, seen = [], set()
    for k, raw in enumerate(data["joints"]):
        where = f"{source}: joint {k}"
        if not isinstance(raw, Mapping):
            raise UserError(f"{where} must be a mapping")
        unknown = sorted(set(raw) - {"name", "terms", "range_deg", "filter"}, key=str)
        if unknown:
            raise UserError(f"{where}: unknown field(s) {', '.join(map(repr, unknown))}")
        for f in ("name", "terms", "range_deg", "filter"):
            if f not in raw:
                raise UserError(f"{where}: missing field {f!r}")
        name = raw["name"]
        if not isinstance(name, str) or not name.strip():
            raise UserError(f"{where}: 'name' must be a non-empty string, got {name!r}")
        where = f"{source}: joint {name!r}"
        if name in seen:
            raise UserError(f"{where} is defined twice")
        seen.add(name)
        terms = raw["terms"]
        if not isinstance(terms, Mapping) or not terms:
            raise UserError(f"{where}: 'terms' must be a non-empty mapping neuron -> gain")
        for n in terms:
            if not isinstance(n, str) or not n:
                raise UserError(f"{where}: terms: neuron names must be non-empty strings, got {n!r}")
        rng = raw["range_deg"]
        if not isinstance(rng, Sequence) or isinstance(rng, str) or len(rng) != 2:
            raise UserError(f"{where}: 'range_deg' must be [min, max]")
        lo, hi = (_number(f"{where}: range_deg", v) for v in rng)
        if not hi > lo:
            raise UserError(f"{where}: range_deg max ({hi}) must exceed min ({lo})")
        filt = raw["filter"]
        if not isinstance(filt, Mapping) or not {"fc1", "fc2"} <= set(filt) or set(filt) - {"fc1", "fc2", "A", "B"}:
            raise UserError(f"{where}: 'filter' needs fc1, fc2 and optionally A, B")
        values = {key: _number(f"{where}: filter {key}", v) for key, v in filt.items()}  # names the joint itself
        # (1 + B * interval) scales the summed input: B < 0 flips its sign once the spike interval
        # exceeds 1/|B|; (1 + A * interval) lengthens RC1: beyond MAX_FILTER_GAIN a 0.1 s interval
        # multiplies it by 1000 or more and nothing passes (docs/input_checks.md)
        if values.get("B", 0.0) < 0:
            raise UserError(f"{where}: filter B must be >= 0 1/s (a negative B inverts the spike sum once the "
                            f"spike interval exceeds 1/|B| s), got {values['B']!r}")
        for key in ("A", "B"):
            if values.get(key, 0.0) > MAX_FILTER_GAIN:
                raise UserError(f"{where}: filter {key} = {values[key]!r} 1/s is above {MAX_FILTER_GAIN:g} 1/s")
        try:
            params = FilterParams(**values)
        except UserError as exc:  # FilterParams' own checks ("filter: ...") do not know the joint
            raise UserError(f"{where}: {exc}") from None
        gains = tuple((str(n), _number(f"{where}: gain of {n}", g)) for n, g in terms.items())
        if all(g == 0 for _, g in gains):
            raise UserError(f"{where}: every gain in 'terms' is 0: the joint would never move")
        joints.append(Joint(name, gains, lo, hi, params))
    return JointMapping(tuple(joints))


def load_joint_mapping(path: str | Path) -> JointMapping:
    data = read_yaml(path, "joint mapping")
    return joint_mapping_from_dict(data, str(path))
