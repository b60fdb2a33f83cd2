"""A walking controller as data: network, frozen readout, servo tick, joint limits, start-up state.

The description is stateless (like revolve2's controller description); the engines'
`cpg.sim.backends.make_instance(controller, backend)` gives a stateful object that advances
one servo tick per `tick()`. Every consumer (the `cpg angles` command, the pipeline's CSVs and
recordings, the firmware export, the serial link, the physics simulation) runs a controller
through that one interface, so none of them carries its own copy of the equations. File layout: docs/controller.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import yaml

from cpg.errors import UserError
from cpg.io.yaml import read_yaml
from cpg.model.inputs import Inputs, inputs_from_dict
from cpg.model.network import Network, NetworkError, _plain, network_from_dict
from cpg.model.readout import FilterParams

FORMAT = "cpg-controller"
#: version 2 adds the optional `inputs` section (sensor inputs); a controller without inputs is
#: written as version 1, so the files of the open-loop stages stay what they were
FORMAT_VERSION = 2
FORMAT_VERSIONS = (1, 2)
#: The servo PWM period of the RedBot's servos: one command per joint per tick.
SERVO_TICK_S = 0.020
#: Longest servo tick a controller file may give (s): a hobby servo holds its position only while
#: pulses keep coming (every 20 ms nominally); a tick of seconds is a unit typo (ms for s), and
#: `servo_tick_s: 1e6` used to be exported to C as 5e8 network updates per tick.
MAX_SERVO_TICK_S = 1.0
STARTUP_POLICIES = ("warm", "cold")


@dataclass(frozen=True)
class JointReadout:
    """One joint: which spike trains are summed, the filter, the frozen scale and the limits."""

    name: str
    terms: tuple[tuple[str, float], ...]  # (neuron, gain) in summation order
    filter: FilterParams
    range_deg: tuple[float, float]  # the calibration window's extremes land here
    positive: float  # divisor of the positive half-wave (frozen at design time)
    negative: float  # divisor of the negative half-wave
    limits_deg: tuple[float, float]  # mechanical limits: commands are clamped to these

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "terms": {n: float(g) for n, g in self.terms},
            "filter": {"fc1": self.filter.fc1, "fc2": self.filter.fc2, "A": self.filter.A, "B": self.filter.B},
            "range_deg": [float(v) for v in self.range_deg],
            "scale": {"positive": float(self.positive), "negative": float(self.negative)},
            "limits_deg": [float(v) for v in self.limits_deg],
        }


@dataclass(frozen=True)
class ControllerState:
    """Everything an instance remembers between updates (arrays in network / readout order)."""

    step: int  # updates done so far
    v: np.ndarray
    g: np.ndarray
    t_fire: np.ndarray
    out: np.ndarray  # bool: fired in the previous update (output on)
    x: np.ndarray  # filter stage 1, per joint
    y: np.ndarray  # filter stage 2
    lasttime: np.ndarray
    tspike: np.ndarray

    @classmethod
    def zeros(cls, n: int, n_joints: int) -> "ControllerState":
        z, zj = np.zeros(n), np.zeros(n_joints)
        return cls(0, z, z.copy(), z.copy(), np.zeros(n, dtype=bool), zj, zj.copy(), zj.copy(), zj.copy())

    def to_dict(self) -> dict[str, Any]:
        return {
            "step": int(self.step),
            "v": [float(x) for x in self.v], "g": [float(x) for x in self.g],
            "t_fire": [float(x) for x in self.t_fire], "out": [int(bool(x)) for x in self.out],
            "filter": {k: [float(x) for x in getattr(self, k)] for k in ("x", "y", "lasttime", "tspike")},
        }

    @classmethod
    def from_dict(cls, data: Any, n: int, n_joints: int, source: str) -> "ControllerState":
        where = f"{source}: startup.state"
        if not isinstance(data, Mapping):
            raise UserError(f"{where} must be a mapping")
        filt = data.get("filter")
        if not isinstance(filt, Mapping):
            raise UserError(f"{where}: missing mapping 'filter'")

        def vector(key, values, size):
            if not isinstance(values, list) or len(values) != size:
                raise UserError(f"{where}: {key!r} must be a list of {size} numbers")
            arr = np.array([_number(f"{where}: {key}", v) for v in values], dtype=np.float64)
            return arr

        step = data.get("step")
        if isinstance(step, bool) or not isinstance(step, int) or step < 0:
            raise UserError(f"{where}: 'step' must be an integer >= 0, got {step!r}")
        out = vector("out", data.get("out"), n)
        if not np.isin(out, (0.0, 1.0)).all():
            raise UserError(f"{where}: 'out' holds 0 or 1 per neuron")
        return cls(step, vector("v", data.get("v"), n), vector("g", data.get("g"), n),
                   vector("t_fire", data.get("t_fire"), n), out.astype(bool),
                   *(vector(f"filter.{k}", filt.get(k), n_joints) for k in ("x", "y", "lasttime", "tspike")))


@dataclass(frozen=True)
class Controller:
    network: Network
    joints: tuple[JointReadout, ...]
    servo_tick_s: float = SERVO_TICK_S
    startup: str = "cold"
    state: ControllerState | None = None  # the warm start-up state
    name: str = "controller"
    calibration: Mapping[str, Any] = field(default_factory=dict, compare=False)
    provenance: Mapping[str, Any] = field(default_factory=dict, compare=False)
    inputs: Inputs | None = None  # sensor inputs (cpg.model.inputs); None: open loop

    def __post_init__(self) -> None:
        object.__setattr__(self, "joints", tuple(self.joints))
        steps = self.servo_tick_s / self.network.h
        if not (math.isfinite(steps) and steps >= 1 and abs(steps - round(steps)) < 1e-9):
            raise UserError(f"controller {self.name!r}: servo_tick_s ({self.servo_tick_s}) must be a whole number "
                            f"of network steps h ({self.network.h})")
        if self.startup not in STARTUP_POLICIES:
            raise UserError(f"controller {self.name!r}: startup policy {self.startup!r} is not one of "
                            f"{', '.join(STARTUP_POLICIES)}")
        if self.startup == "warm" and self.state is None:
            raise UserError(f"controller {self.name!r}: startup 'warm' needs a recorded state")
        known = set(self.network.names)
        seen = set()
        for j in self.joints:
            if j.name in seen:
                raise UserError(f"controller {self.name!r}: joint {j.name!r} is defined twice")
            seen.add(j.name)
            for neuron, _ in j.terms:
                if neuron not in known:
                    raise UserError(f"controller {self.name!r}: joint {j.name!r} sums neuron {neuron!r}, "
                                    f"which is not in the network")

    @property
    def steps_per_tick(self) -> int:
        return int(round(self.servo_tick_s / self.network.h))

    @property
    def joint_names(self) -> list[str]:
        return [j.name for j in self.joints]

    def initial_state(self) -> ControllerState:
        """Where `reset()` puts an instance: the recorded state (warm) or all zeros (cold)."""
        if self.startup == "warm":
            return self.state
        return ControllerState.zeros(self.network.n, len(self.joints))

    def with_startup(self, startup: str) -> "Controller":
        return replace(self, startup=startup)

    def to_dict(self) -> dict[str, Any]:
        net = self.network.to_dict()
        net.pop("name", None)
        net.pop("meta", None)
        data: dict[str, Any] = {
            "format": FORMAT, "format_version": FORMAT_VERSION if self.inputs is not None else 1, "name": self.name,
            "servo_tick_s": float(self.servo_tick_s), "network": net,
            "readout": {"joints": [j.to_dict() for j in self.joints]},
            "startup": {"policy": self.startup},
        }
        if self.state is not None:
            data["startup"]["state"] = self.state.to_dict()
        if self.inputs is not None:
            data["inputs"] = self.inputs.to_dict()
        if self.calibration:
            data["calibration"] = _plain(self.calibration)
        if self.provenance:
            data["provenance"] = _plain(self.provenance)
        return data


def _number(where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise UserError(f"{where} must be a finite number, got {value!r}")
    return float(value)


def _pair(where: str, value: Any) -> tuple[float, float]:
    if not isinstance(value, Sequence) or isinstance(value, str) or len(value) != 2:
        raise UserError(f"{where} must be [min, max]")
    lo, hi = (_number(where, v) for v in value)
    if not hi > lo:
        raise UserError(f"{where}: max ({hi}) must exceed min ({lo})")
    return lo, hi


def _joint_from_dict(raw: Any, where: str) -> JointReadout:
    if not isinstance(raw, Mapping):
        raise UserError(f"{where} must be a mapping")
    needed = ("name", "terms", "filter", "range_deg", "scale", "limits_deg")
    unknown = sorted(set(raw) - set(needed))
    if unknown:
        raise UserError(f"{where}: unknown field(s) {', '.join(map(repr, unknown))}")
    for key in needed:
        if raw.get(key) is None:
            raise UserError(f"{where}: missing field {key!r}")
    if not isinstance(raw["name"], str) or not raw["name"]:
        raise UserError(f"{where}: 'name' must be a non-empty string, got {raw['name']!r}")
    where = f"{where.rsplit(':', 1)[0]}: joint {raw['name']!r}"
    terms = raw["terms"]
    if not isinstance(terms, Mapping) or not terms:
        raise UserError(f"{where}: 'terms' must be a non-empty mapping neuron -> gain")
    filt = raw["filter"]
    if not isinstance(filt, Mapping) or not {"fc1", "fc2"} <= set(filt) or set(filt) - {"fc1", "fc2", "A", "B"}:
        raise UserError(f"{where}: 'filter' needs fc1, fc2 and optionally A, B")
    try:
        params = FilterParams(**{k: _number(f"{where}: filter {k}", v) for k, v in filt.items()})
    except UserError as exc:
        raise UserError(f"{where}: {exc}") from None
    sc = raw["scale"]
    if not isinstance(sc, Mapping) or set(sc) != {"positive", "negative"}:
        raise UserError(f"{where}: 'scale' must be {{positive: divisor, negative: divisor}}")
    positive, negative = (_number(f"{where}: scale {k}", sc[k]) for k in ("positive", "negative"))
    if not (positive > 0 and negative > 0):
        raise UserError(f"{where}: scale divisors must be > 0, got positive={positive}, negative={negative}")
    return JointReadout(
        raw["name"], tuple((str(n), _number(f"{where}: gain of {n}", g)) for n, g in terms.items()), params,
        _pair(f"{where}: range_deg", raw["range_deg"]), positive, negative, _pair(f"{where}: limits_deg", raw["limits_deg"]),
    )


def _check_joints_against_network(joints: Sequence[JointReadout], net: Network, source: str) -> None:
    """What a joint's numbers must satisfy given the network (docs/input_checks.md, controller files):
    filter cut-offs below the step's Nyquist frequency (the filter is sampled once per step), the
    interval gains as a joint mapping takes them, and limits that overlap the range the readout
    maps onto (disjoint ones pin every command to one limit)."""
    from cpg.model.readout import MAX_FILTER_GAIN

    nyquist = 1.0 / (2.0 * net.h)
    for j in joints:
        where = f"{source}: joint {j.name!r}"
        for key in ("fc1", "fc2"):
            fc = getattr(j.filter, key)
            if fc >= nyquist:
                raise UserError(f"{where}: filter {key} = {fc!r} Hz is not below the Nyquist frequency {nyquist:g} Hz "
                                f"of the network's step h = {net.h!r} s")
        if j.filter.B < 0:
            raise UserError(f"{where}: filter B must be >= 0 1/s (a negative B inverts the spike sum once the "
                            f"spike interval exceeds 1/|B| s), got {j.filter.B!r}")
        for key in ("A", "B"):
            if getattr(j.filter, key) > MAX_FILTER_GAIN:
                raise UserError(f"{where}: filter {key} = {getattr(j.filter, key)!r} 1/s is above {MAX_FILTER_GAIN:g} 1/s")
        (lo, hi), (llo, lhi) = j.range_deg, j.limits_deg
        if llo >= hi or lhi <= lo:
            raise UserError(f"{where}: limits_deg [{llo:g}, {lhi:g}] do not overlap range_deg [{lo:g}, {hi:g}]: "
                            f"every command would be pinned to a limit")


def is_controller_file(data: Any) -> bool:
    return isinstance(data, Mapping) and data.get("format") == FORMAT


def controller_from_dict(data: Any, source: str = "controller") -> Controller:
    """Parse and validate a controller file's contents (docs/controller.md)."""
    if not is_controller_file(data):
        raise UserError(f"{source}: not a controller file (expected 'format: {FORMAT}')")
    version = data.get("format_version")
    if isinstance(version, bool) or version not in FORMAT_VERSIONS:
        raise UserError(f"{source}: format_version {version!r} is not supported (this cpg reads "
                        f"{', '.join(map(str, FORMAT_VERSIONS))})")
    known = {"format", "format_version", "name", "servo_tick_s", "network", "readout", "startup", "calibration",
             "provenance"} | ({"inputs"} if version >= 2 else set())
    unknown = sorted(set(data) - known)
    if unknown:
        raise UserError(f"{source}: unknown top-level key(s) {', '.join(map(repr, unknown))}"
                        + (" (sensor inputs need format_version: 2)" if "inputs" in unknown else ""))
    for key in ("network", "readout", "servo_tick_s"):
        if key not in data:
            raise UserError(f"{source}: missing field {key!r}")
    try:
        net = network_from_dict(data["network"], f"{source}: network")
    except NetworkError as exc:
        raise UserError(str(exc)) from None
    name = str(data.get("name", Path(source).stem))
    net = replace(net, name=name)
    readout = data["readout"]
    if not isinstance(readout, Mapping) or not isinstance(readout.get("joints"), list) or not readout["joints"]:
        raise UserError(f"{source}: 'readout' needs a non-empty list 'joints'")
    joints = tuple(_joint_from_dict(raw, f"{source}: readout joint {k}") for k, raw in enumerate(readout["joints"]))
    _check_joints_against_network(joints, net, source)
    tick = _number(f"{source}: servo_tick_s", data["servo_tick_s"])
    if not 0 < tick <= MAX_SERVO_TICK_S:
        raise UserError(f"{source}: servo_tick_s = {tick!r} s is outside (0, {MAX_SERVO_TICK_S:g}] s "
                        f"(one servo command per tick; the RedBot's servos take one every {SERVO_TICK_S:g} s)")
    startup = data.get("startup") or {"policy": "cold"}
    if not isinstance(startup, Mapping):
        raise UserError(f"{source}: 'startup' must be a mapping")
    policy = startup.get("policy", "cold")
    state = None
    if startup.get("state") is not None:
        state = ControllerState.from_dict(startup["state"], net.n, len(joints), source)
    for key in ("calibration", "provenance"):
        if data.get(key) is not None and not isinstance(data[key], Mapping):
            raise UserError(f"{source}: {key!r} must be a mapping")
    inputs = None
    if data.get("inputs") is not None:
        inputs = inputs_from_dict(data["inputs"], source, net.names, [j.name for j in joints], tick)
    return Controller(net, joints, tick, policy, state, name,
                      dict(data.get("calibration") or {}), dict(data.get("provenance") or {}), inputs)


def load_controller(path: str | Path) -> Controller:
    data = read_yaml(path, "controller file")
    return controller_from_dict(data, str(path))


def save_controller(ctl: Controller, path: str | Path) -> None:
    """Write a controller file that `load_controller` reads back exactly (floats as repr)."""
    Path(path).write_text(yaml.safe_dump(ctl.to_dict(), sort_keys=False, width=120))
