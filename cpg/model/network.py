"""Spiking networks as data: neurons, inhibitory links, update order, integrator.

A `Network` is a frozen description; it knows nothing about how it is simulated.
`load_network` reads the YAML/JSON network file and validates every field before
any numerical code runs, so a bad file fails with one line naming the culprit.

Negative tau: the thesis' printed table13 (3.5 Hz, 45 deg) has tau = -12028.83. We
apply the equation dg/dt = -g/tau literally: a negative tau makes the adaptation
variable *grow* with time constant |tau| between spikes. With |tau| in the thousands of
seconds this changes g by less than 0.01 % over a 2 s window, so the row still behaves
as an adapting neuron. It is accepted (it is what the thesis' GA produced); the GA's
optional bounds keep tau positive.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import yaml

from cpg.io.yaml import read_yaml

#: Order of the per-neuron parameter columns in every parameter array.
PARAM_FIELDS = ("vthresh", "a", "b", "ginc", "d", "tau", "c", "t_reset")
REQUIRED_FIELDS = ("vthresh", "a", "b", "ginc", "d", "tau")
#: Column of each parameter in a parameter array (numba reads these module-level ints as constants).
COL_VTHRESH, COL_A, COL_B, COL_GINC, COL_D, COL_TAU, COL_C, COL_T_RESET = (PARAM_FIELDS.index(f) for f in (
    "vthresh", "a", "b", "ginc", "d", "tau", "c", "t_reset"))
ORDERS = ("gauss-seidel", "jacobi")
INTEGRATORS = ("split", "joint")
#: The simulators' integer codes of the named update orders and integrators (derived here only).
ORDER_CODES = {name: k for k, name in enumerate(ORDERS)}
INTEGRATOR_CODES = {name: k for k, name in enumerate(INTEGRATORS)}
GAUSS_SEIDEL, JACOBI = ORDER_CODES["gauss-seidel"], ORDER_CODES["jacobi"]
SPLIT, JOINT = INTEGRATOR_CODES["split"], INTEGRATOR_CODES["joint"]
#: The network step (s): 2 ms (docs/model.md#conventions). The one home of the default: every
#: function, network file and report that does not name its own step uses this.
DEFAULT_H = 0.002
DEFAULT_ORDER = "gauss-seidel"
#: Bytes per neuron and step of a run that keeps its traces (the raster's uint8, v and g in float64): the unit
#: of every memory estimate (the pipeline config's size checks, `cpg simulate`, `cpg angles`); 1 without traces.
TRACE_BYTES_PER_NEURON_STEP = 1 + 8 + 8
#: "split" (v with g frozen, then g) is the thesis' flow chart (Figure 11). It is the
#: default because it is what produced the thesis' tables; see docs/simulator.md.
DEFAULT_INTEGRATOR = "split"
#: RK4's stability limit on the negative real axis: h * lambda must stay below 2.785 (|R| < 1).
RK4_LIMIT = 2.785


class NetworkError(ValueError):
    """A network description that cannot be simulated; the message names the culprit."""


def t_reset_for(frequency_hz: float) -> float:
    """The IFA2 reset time the thesis uses for an oscillator at frequency f: 11 / (24 f) s (stages 1, 2, human, Canonical)."""
    f = float(frequency_hz)
    if not (math.isfinite(f) and f > 0):
        raise NetworkError(f"frequency must be a finite number > 0 Hz, got {frequency_hz!r}")
    return 11.0 / (24.0 * f)


@dataclass(frozen=True)
class Neuron:
    """One IFA neuron; ``t_reset=None`` is plain IFA, a number makes it IFA2."""

    name: str
    vthresh: float
    a: float
    b: float
    ginc: float
    d: float
    tau: float
    c: float = 0.0
    t_reset: float | None = None

    def values(self) -> tuple[float, ...]:
        """Parameters in `PARAM_FIELDS` order; plain IFA's t_reset is +inf (never resets)."""
        t_reset = math.inf if self.t_reset is None else self.t_reset
        return (self.vthresh, self.a, self.b, self.ginc, self.d, self.tau, self.c, t_reset)


@dataclass(frozen=True)
class Connection:
    """Inhibitory link: while `source` spikes, `target` receives `weight` for one step."""

    source: str
    target: str
    weight: float


@dataclass(frozen=True)
class Network:
    neurons: tuple[Neuron, ...]
    connections: tuple[Connection, ...] = ()
    h: float = DEFAULT_H
    order: str = DEFAULT_ORDER
    integrator: str = DEFAULT_INTEGRATOR
    name: str = "network"
    meta: Mapping[str, Any] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "neurons", tuple(self.neurons))
        object.__setattr__(self, "connections", tuple(self.connections))
        validate(self)

    @property
    def n(self) -> int:
        return len(self.neurons)

    @property
    def names(self) -> list[str]:
        return [nrn.name for nrn in self.neurons]

    def index(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise NetworkError(f"{self.name}: no neuron named {name!r}") from None

    def params(self) -> np.ndarray:
        """(n, 8) float64 array, columns `PARAM_FIELDS`."""
        return np.array([nrn.values() for nrn in self.neurons], dtype=np.float64).reshape(self.n, 8)

    def weights(self) -> np.ndarray:
        """(n, n) float64 matrix ``W[source, target]``; repeated links add up."""
        w = np.zeros((self.n, self.n))
        for con in self.connections:
            w[self.index(con.source), self.index(con.target)] += con.weight
        return w

    def with_neurons(self, **changes: Mapping[str, float]) -> "Network":
        """Copy with some neurons' fields changed: ``net.with_neurons(CPG1={"a": 5})``."""
        neurons = list(self.neurons)
        for name, fields in changes.items():
            i = self.index(name)
            neurons[i] = replace(neurons[i], **fields)
        return replace(self, neurons=tuple(neurons))

    def to_dict(self) -> dict[str, Any]:
        def neuron_dict(nrn: Neuron) -> dict[str, Any]:
            d = {"name": nrn.name}
            for f in PARAM_FIELDS:
                value = getattr(nrn, f)
                if value is not None:
                    d[f] = float(value)
            return d

        data = {
            "name": self.name,
            "h": self.h,
            "order": self.order,
            "integrator": self.integrator,
            "neurons": [neuron_dict(nrn) for nrn in self.neurons],
            "connections": [
                {"source": c.source, "target": c.target, "weight": float(c.weight)} for c in self.connections
            ],
        }
        if any(c.weight > 0 for c in self.connections):
            data["excitatory"] = True  # positive weights are meant (load_network refuses them otherwise)
        if self.meta:
            data["meta"] = _plain(self.meta)
        return data


def _plain(obj: Any) -> Any:
    """`meta` as plain YAML/JSON types (numpy scalars and tuples become floats, ints, lists)."""
    if isinstance(obj, Mapping):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (np.integer, int)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        return float(obj)
    return obj


def _finite(where: str, field_name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise NetworkError(f"{where}: field {field_name!r} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise NetworkError(f"{where}: field {field_name!r} must be finite, got {value!r}")
    return value


def validate(net: Network) -> None:
    """Raise `NetworkError` for anything the kernel cannot simulate faithfully."""
    where = net.name
    h = _finite(where, "h", net.h)
    if h <= 0:
        raise NetworkError(f"{where}: h must be > 0 s, got {net.h!r}")
    if net.order not in ORDERS:
        raise NetworkError(f"{where}: unknown order {net.order!r}; choose one of {', '.join(ORDERS)}")
    if net.integrator not in INTEGRATORS:
        raise NetworkError(
            f"{where}: unknown integrator {net.integrator!r}; choose one of {', '.join(INTEGRATORS)}"
        )
    if not net.neurons:
        raise NetworkError(f"{where}: the network has no neurons")
    seen: set[str] = set()
    for nrn in net.neurons:
        label = f"{where}: neuron {nrn.name!r}"
        if not isinstance(nrn.name, str) or not nrn.name:
            raise NetworkError(f"{where}: every neuron needs a non-empty string name, got {nrn.name!r}")
        if nrn.name in seen:
            raise NetworkError(f"{label} is defined twice")
        seen.add(nrn.name)
        for f in PARAM_FIELDS:
            value = getattr(nrn, f)
            if f == "t_reset" and value is None:
                continue
            _finite(label, f, value)
        if nrn.tau == 0:
            raise NetworkError(f"{label}: tau must not be 0 (dg/dt = -g/tau)")
        # RK4 stability (docs/input_checks.md): dv/dt decays at rate b + g, dg/dt at 1/tau. g is 0 at
        # rest and ginc right after a first spike; it can grow further (spikes closer than tau add up),
        # which the kernel catches at run time if v or g stops being finite.
        rate = nrn.b + max(nrn.ginc, 0.0)
        if h * rate >= RK4_LIMIT:
            raise NetworkError(
                f"{label}: h*(b + ginc) = {h * rate:.4g} is not below RK4's stability limit {RK4_LIMIT} "
                f"(h = {h!r} s, b = {nrn.b!r}, ginc = {nrn.ginc!r}): after a spike every step amplifies v's "
                "error; reduce h, b or ginc")
        if nrn.tau > 0 and h / nrn.tau >= RK4_LIMIT:
            raise NetworkError(f"{label}: h/tau = {h / nrn.tau:.4g} is not below RK4's stability limit {RK4_LIMIT} "
                               f"(h = {h!r} s, tau = {nrn.tau!r} s); reduce h or raise tau")
        if nrn.t_reset is not None and nrn.t_reset < 0:
            raise NetworkError(f"{label}: t_reset must be >= 0 s, got {nrn.t_reset!r}")
    for k, con in enumerate(net.connections):
        label = f"{where}: connection {k} ({con.source} -> {con.target})"
        for end in (con.source, con.target):
            if end not in seen:
                raise NetworkError(f"{label}: unknown neuron {end!r}")
        if con.source == con.target:
            raise NetworkError(f"{label}: a neuron cannot be linked to itself")
        _finite(label, "weight", con.weight)


def network_from_dict(data: Any, source: str = "network") -> Network:
    """Build and validate a `Network` from the parsed file contents."""
    if not isinstance(data, Mapping):
        raise NetworkError(f"{source}: expected a mapping with 'neurons' and 'connections', got {type(data).__name__}")
    known = {"name", "h", "order", "integrator", "neurons", "connections", "meta", "excitatory"}
    unknown = sorted(set(data) - known, key=str)
    if unknown:
        raise NetworkError(f"{source}: unknown top-level key(s) {', '.join(map(repr, unknown))}")
    if "neurons" not in data:
        raise NetworkError(f"{source}: missing field 'neurons'")
    raw_neurons = data["neurons"]
    if not isinstance(raw_neurons, list):
        raise NetworkError(f"{source}: 'neurons' must be a list")
    neurons = []
    for k, raw in enumerate(raw_neurons):
        if not isinstance(raw, Mapping):
            raise NetworkError(f"{source}: neuron {k} must be a mapping, got {raw!r}")
        name = raw.get("name")
        label = f"{source}: neuron {name!r}" if name is not None else f"{source}: neuron {k}"
        if name is None:
            raise NetworkError(f"{label}: missing field 'name'")
        bad = sorted(set(raw) - set(PARAM_FIELDS) - {"name"}, key=str)
        if bad:
            raise NetworkError(f"{label}: unknown field(s) {', '.join(map(repr, bad))}")
        for f in REQUIRED_FIELDS:
            if raw.get(f) is None:  # absent or null (`a:` / `a: null`)
                raise NetworkError(f"{label}: missing field {f!r}")
        values = {f: _finite(label, f, raw[f]) for f in PARAM_FIELDS if f in raw and raw[f] is not None}
        neurons.append(Neuron(name=str(name), **values))
    if "excitatory" in data and not isinstance(data["excitatory"], bool):
        raise NetworkError(f"{source}: 'excitatory' must be true or false, got {data['excitatory']!r}")
    connections = []
    raw_cons = data.get("connections") or []
    if not isinstance(raw_cons, list):
        raise NetworkError(f"{source}: 'connections' must be a list")
    for k, raw in enumerate(raw_cons):
        if not isinstance(raw, Mapping):
            raise NetworkError(f"{source}: connection {k} must be a mapping, got {raw!r}")
        for f in ("source", "target", "weight"):
            if f not in raw:
                raise NetworkError(f"{source}: connection {k}: missing field {f!r}")
        connections.append(
            Connection(str(raw["source"]), str(raw["target"]), _finite(f"{source}: connection {k}", "weight", raw["weight"]))
        )
        if connections[-1].weight > 0 and data.get("excitatory") is not True:
            raise NetworkError(
                f"{source}: connection {k} ({raw['source']} -> {raw['target']}): weight {raw['weight']!r} > 0 is "
                "excitatory; links are inhibitory (weight < 0) unless the file says 'excitatory: true'")
    meta = data.get("meta")
    if meta is None:
        meta = {}
    elif not isinstance(meta, Mapping):
        raise NetworkError(f"{source}: 'meta' must be a mapping, got {type(meta).__name__}")
    h = data.get("h", DEFAULT_H)
    return Network(
        neurons=tuple(neurons),
        connections=tuple(connections),
        h=_finite(source, "h", h),
        order=data.get("order", DEFAULT_ORDER),
        integrator=data.get("integrator", DEFAULT_INTEGRATOR),
        name=str(data.get("name", source)),
        meta=dict(meta),
    )


def load_network(path: str | Path) -> Network:
    """Read a network file (YAML, or JSON, which YAML also parses), or the network of a controller file."""
    path = Path(path)
    data = read_yaml(path, "network file", NetworkError)
    if isinstance(data, Mapping) and data.get("format") == "cpg-controller":  # docs/controller.md
        net = network_from_dict(data.get("network"), source=f"{path}: network")
        return replace(net, name=str(data.get("name", path.stem)))
    net = network_from_dict(data, source=str(path))
    if "name" not in (data or {}):
        net = replace(net, name=path.stem)
    return net


def save_network(net: Network, path: str | Path) -> None:
    """Write a network file that `load_network` reads back exactly (floats as repr)."""
    path = Path(path)
    if path.suffix == ".json":
        path.write_text(json.dumps(net.to_dict(), indent=2) + "\n")
    else:
        path.write_text(yaml.safe_dump(net.to_dict(), sort_keys=False, width=120))

