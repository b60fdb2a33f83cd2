"""The controller backend ``c``: the generated firmware, built for the host, run through ctypes.

``make_instance(controller, backend="c", dtype="float64" | "float32")`` (`cpg.sim.backends`) exports the
controller in that float format (``CInstance(controller, "fixed")`` gives the fixed-point
build, which the controller interface has no dtype for), builds ``libcpg.so`` with the
export's Makefile and calls it. Builds are cached per (controller, format, firmware
sources) under ``$CPG_FIRMWARE_CACHE`` (default ``~/.cache/cpg/firmware``).
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import os
from pathlib import Path

import numpy as np

from cpg.errors import UserError
from cpg.firmware.build import make
from cpg.firmware.export import FORMATS, MAX_LEVEL, export, firmware_sources_sha256
from cpg.model.controller import ControllerState
from cpg.sim.instance import InstanceBase

_DOUBLE_P = ctypes.POINTER(ctypes.c_double)
_U8_P = ctypes.POINTER(ctypes.c_uint8)


def cache_dir() -> Path:
    return Path(os.environ.get("CPG_FIRMWARE_CACHE", Path.home() / ".cache" / "cpg" / "firmware"))


def build_library(controller, fmt: str, sensor_trace=None) -> Path:
    """Export and build `controller` as a host shared library (cached); returns its path.
    `sensor_trace`: the samples a controller with inputs has its fixed-point formats sized on (`export`)."""
    if fmt not in FORMATS:
        raise UserError(f"unknown firmware format {fmt!r}; choose one of {', '.join(FORMATS)}")
    keyed = [controller.to_dict(), fmt, firmware_sources_sha256()] + ([sensor_trace] if sensor_trace is not None else [])
    key = hashlib.sha256(json.dumps(keyed, sort_keys=True, default=str).encode()).hexdigest()[:20]
    out = cache_dir() / f"{controller.name}-{fmt}-{key}"
    lib = out / "build" / "host" / "libcpg.so"
    if not lib.exists():
        # the backend is itself the measurement of a format against float64: it runs what the
        # format computes, however far off that is (`cpg firmware export` measures and refuses)
        export(controller, fmt, out, tolerance_deg=None, measure=False, sensor_trace=sensor_trace)
        make(out, "host-lib")
    return lib


def _p(arr: np.ndarray, ptype):
    return arr.ctypes.data_as(ptype)


class CInstance(InstanceBase):
    """A controller instance whose ticks run in the generated C core."""

    def __init__(self, controller, dtype: str = "float64", library: str | Path | None = None, sensor_trace=None):
        """`library`: an already built ``libcpg.so`` of this controller (else built and cached, with the
        fixed-point formats sized on `sensor_trace` if given: `cpg.firmware.export.export`)."""
        self.fmt = dtype if dtype in FORMATS else "float64"
        self.lib = ctypes.CDLL(str(library or build_library(controller, self.fmt, sensor_trace)))
        self.lib.cpg_lib_state_size.restype = ctypes.c_size_t
        self.lib.cpg_lib_saturations.restype = ctypes.c_uint32
        self.lib.cpg_lib_saturations.argtypes = [ctypes.c_void_p]
        self.lib.cpg_lib_run.argtypes = [ctypes.c_void_p, ctypes.c_uint32, _DOUBLE_P, _DOUBLE_P, _U8_P]
        self.lib.cpg_lib_get_state.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint32)] + [_DOUBLE_P] * 3 + \
            [_U8_P] + [_DOUBLE_P] * 4
        self.lib.cpg_lib_set_state.argtypes = [ctypes.c_void_p, ctypes.c_uint32] + [_DOUBLE_P] * 3 + [_U8_P] + \
            [_DOUBLE_P] * 4
        self.lib.cpg_lib_inputs.argtypes = [ctypes.c_void_p, _DOUBLE_P, _U8_P]
        self.lib.cpg_lib_reset_inputs.argtypes = [ctypes.c_void_p]
        self.buf = ctypes.create_string_buffer(self.lib.cpg_lib_state_size())
        self.lib.cpg_lib_init(self.buf)
        self.n = controller.network.n
        self.n_joints = len(controller.joints)
        self.steps_per_tick = controller.steps_per_tick
        super().__init__(controller)

    def _advance(self, n_ticks: int):
        angles = np.zeros((n_ticks, self.n_joints))
        commands = np.zeros((n_ticks, self.n_joints))
        raster = np.zeros((n_ticks * self.steps_per_tick, self.n), dtype=np.uint8)
        self.lib.cpg_lib_run(self.buf, n_ticks, _p(angles, _DOUBLE_P), _p(commands, _DOUBLE_P), _p(raster, _U8_P))
        return raster, angles, commands

    def reset_inputs(self) -> None:
        self.lib.cpg_lib_reset_inputs(self.buf)
        super().reset_inputs()

    def _check_levels(self, levels: np.ndarray) -> None:
        heard = levels[~np.isnan(levels)]
        if self.fmt == "fixed" and not np.all(np.abs(heard) <= MAX_LEVEL):
            raise UserError(f"tick(sensors): fixed point takes sensor levels within +-{MAX_LEVEL:g} (Q16.16), "
                            f"got {heard.tolist()}")

    def _apply_levels(self, levels: np.ndarray) -> None:
        """The generated C's own input term (cpg_inputs), not the Python one: what the robot runs."""
        present = np.ascontiguousarray(~np.isnan(levels), dtype=np.uint8)
        level = np.ascontiguousarray(np.where(present == 1, levels, 0.0), dtype=np.float64)
        self.lib.cpg_lib_inputs(self.buf, _p(level, _DOUBLE_P), _p(present, _U8_P))

    def saturations(self) -> int:
        """Additions/products of v, G or the filter the fixed build saturated at int32 since start-up
        (firmware/core/cpg_fixed.h); 0 for the float builds. Restoring a state does not reset it."""
        return int(self.lib.cpg_lib_saturations(self.buf))

    def state(self) -> ControllerState:
        n, J = self.n, self.n_joints
        step = ctypes.c_uint32()
        v, g, tf = np.zeros(n), np.zeros(n), np.zeros(n)
        out = np.zeros(n, dtype=np.uint8)
        x, y, lt, ts = np.zeros(J), np.zeros(J), np.zeros(J), np.zeros(J)
        self.lib.cpg_lib_get_state(self.buf, ctypes.byref(step), *(_p(a, _DOUBLE_P) for a in (v, g, tf)),
                                   _p(out, _U8_P), *(_p(a, _DOUBLE_P) for a in (x, y, lt, ts)))
        return ControllerState(int(step.value), v, g, tf, out.astype(bool), x, y, lt, ts)

    def restore(self, state: ControllerState) -> None:
        arrays = [np.ascontiguousarray(a, dtype=np.float64) for a in (state.v, state.g, state.t_fire)]
        out = np.ascontiguousarray(state.out, dtype=np.uint8)
        filt = [np.ascontiguousarray(a, dtype=np.float64) for a in (state.x, state.y, state.lasttime, state.tspike)]
        self.lib.cpg_lib_set_state(self.buf, int(state.step), *(_p(a, _DOUBLE_P) for a in arrays), _p(out, _U8_P),
                                   *(_p(a, _DOUBLE_P) for a in filt))
